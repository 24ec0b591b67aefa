//! `--shard i/n`: which cases of a grid a run takes. The n shards of a
//! grid get about equal predicted cost ([`Split::balanced`]), not equal
//! case counts, and every task computes the same split from the grid
//! alone, without talking to the others.

use crate::grid::{Case, Plan};

/// `--shard i/n` (1 ≤ i ≤ n): shard i of the grid's cost-balanced split
/// into n ([`Split`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// This shard, from 1.
    pub index: usize,
    /// Number of shards.
    pub count: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { index: 1, count: 1 };

    /// `iofn`, as in part and lock file names.
    pub fn tag(&self) -> String {
        format!("{}of{}", self.index, self.count)
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || {
            let shown: String = s.chars().take(40).collect();
            format!("--shard {shown}: expected i/n with 1 ≤ i ≤ n (e.g. 1/4)")
        };
        let (a, b) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (usize, usize) = (
            a.trim().parse().map_err(|_| bad())?,
            b.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || i == 0 || i > n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }
}

/// Every case's [`Plan::predicted_cost`], computed in parallel (a stability
/// cell's is an eigenvalue prediction).
pub fn predicted_costs(plan: &Plan) -> Vec<f64> {
    use rayon::prelude::*;
    plan.cases
        .par_iter()
        .map(|c: &Case| plan.predicted_cost(c))
        .collect()
}

/// The cost of a case for the split: its predicted cost rounded down
/// to a power of 2^(1/8) (9 % steps), so that the split does not depend on
/// the last bits of a floating-point prediction, which may differ between
/// the processors of a cluster: a cost then changes bucket only when it
/// lies within about 1e-13 of a bucket's edge.
pub fn bucket(c: f64) -> u64 {
    if c.is_finite() && c >= 1.0 {
        (c.log2() * 8.0).floor() as u64 + 1
    } else {
        0
    }
}

/// The owner (0-based shard) of every case of a grid split into n shards.
#[derive(Debug, Clone, PartialEq)]
pub struct Split {
    /// Shards.
    pub count: usize,
    /// The shard of each case, by case index.
    pub owner: Vec<u32>,
}

impl Split {
    /// Longest processing time first: cases by bucketed cost ([`bucket`],
    /// as 2^(b/8)), largest first (ties by index), each to the shard with
    /// the least cost so far (ties by shard number). At most 4/3 of the best
    /// split's largest shard (Graham's bound).
    pub fn balanced(buckets: &[u64], count: usize) -> Split {
        let mut order: Vec<usize> = (0..buckets.len()).collect();
        order.sort_by(|&a, &b| buckets[b].cmp(&buckets[a]).then(a.cmp(&b)));
        let mut load = vec![0.0f64; count];
        let mut owner = vec![0u32; buckets.len()];
        for i in order {
            let s = (0..count)
                .min_by(|&a, &b| load[a].total_cmp(&load[b]).then(a.cmp(&b)))
                .unwrap_or(0);
            load[s] += bucket_cost(buckets[i]);
            owner[i] = s as u32;
        }
        Split { count, owner }
    }

    /// The split by index, case k to shard k mod n (for comparison).
    pub fn by_index(cases: usize, count: usize) -> Split {
        Split {
            count,
            owner: (0..cases).map(|k| (k % count) as u32).collect(),
        }
    }

    /// The split of `plan` that `--shard i/count` runs (everything in one
    /// shard when count is 1, without computing any cost).
    pub fn of(plan: &Plan, count: usize) -> Split {
        if count <= 1 {
            return Split::by_index(plan.cases.len(), 1);
        }
        Split::of_costs(&predicted_costs(plan), count)
    }

    /// The split by these predicted costs ([`bucket`], [`Split::balanced`]).
    pub fn of_costs(costs: &[f64], count: usize) -> Split {
        let buckets: Vec<u64> = costs.iter().map(|&c| bucket(c)).collect();
        Split::balanced(&buckets, count)
    }

    /// `n:HASH`, the FNV-1a of the owners: two tasks that computed
    /// different splits of one grid (which would put a case in two shards
    /// or none) write different fingerprints, which `--resume` and
    /// `sweep verify` refuse to mix.
    pub fn fingerprint(&self) -> String {
        let bytes: Vec<u8> = self.owner.iter().flat_map(|o| o.to_le_bytes()).collect();
        format!("{}:{}", self.count, crate::grid::fnv1a(&bytes))
    }

    /// Whether case `index` belongs to `shard` (of this split's count).
    pub fn contains(&self, shard: Shard, index: usize) -> bool {
        self.owner
            .get(index)
            .is_some_and(|&o| o as usize + 1 == shard.index)
    }

    /// Largest shard's cost ÷ the mean shard's, by `costs`.
    pub fn imbalance(&self, costs: &[f64]) -> f64 {
        let mut load = vec![0.0f64; self.count];
        for (k, &o) in self.owner.iter().enumerate() {
            load[o as usize] += costs[k];
        }
        let total: f64 = load.iter().sum();
        if total > 0.0 {
            load.iter().fold(0.0f64, |a, &b| a.max(b)) * self.count as f64 / total
        } else {
            1.0
        }
    }
}

/// The cost a bucket stands for, 2^((b − 1)/8) (0 for bucket 0).
fn bucket_cost(b: u64) -> f64 {
    if b == 0 {
        0.0
    } else {
        ((b - 1) as f64 / 8.0).exp2()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_balanced_split_is_within_grahams_bound_and_beats_the_index_split() {
        // one long case and many short ones, in an order the index split
        // handles badly: every 4th case is long
        let costs: Vec<f64> = (0..40)
            .map(|k| if k % 4 == 0 { 64.0 } else { 1.0 })
            .collect();
        let buckets: Vec<u64> = costs.iter().map(|&c| bucket(c)).collect();
        let balanced = Split::balanced(&buckets, 4);
        let by_index = Split::by_index(40, 4);
        // by index: shard 1 holds all ten long cases
        assert_eq!(by_index.imbalance(&costs), 640.0 * 4.0 / 670.0);
        let lower_bound = (670.0f64 / 4.0).max(64.0);
        let largest = balanced.imbalance(&costs) * 670.0 / 4.0;
        assert!(largest <= 4.0 / 3.0 * lower_bound, "{largest}");
        // and here it is the best split: some shard holds 3 of the 10 long
        // cases (192), and LPT gives the short ones to the others
        assert_eq!(largest, 192.0);
        // every case in exactly one shard
        assert!(balanced.owner.iter().all(|&o| o < 4));
    }

    #[test]
    fn the_split_ignores_differences_below_its_buckets_and_is_deterministic() {
        let costs: [f64; 5] = [1000.0, 999.9999999999999, 1000.0000000000001, 10.0, 2.0e6];
        let b: Vec<u64> = costs.iter().map(|&c| bucket(c)).collect();
        // 2^(79/8) ≈ 945 ≤ 1000 < 2^(80/8) = 1024: bucket 80
        assert_eq!(b[0], 80);
        assert_eq!(b[0], b[1]);
        assert_eq!(b[0], b[2]);
        assert_eq!(Split::balanced(&b, 3), Split::balanced(&b, 3));
    }
}
