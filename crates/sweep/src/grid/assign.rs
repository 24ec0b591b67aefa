//! The parameter assignments of a grid, case by case, computed from the
//! case's index.

use toml::Value;

/// Rows of values for a list of parameters: one axis (each row one of its
/// values, or one row of a zipped axis or of a sampling design), or a block
/// of explicit cases (one `[[case]]` table, or the rows of a cases file).
/// Names are held once, so a block of a million rows costs its values only.
#[derive(Debug, Clone, Default, PartialEq)]
pub(super) struct Block {
    /// The parameters, in column order.
    pub(super) names: Vec<String>,
    /// The rows, each one value per name.
    pub(super) rows: Vec<Vec<Value>>,
}

impl Block {
    /// A block of one row: the (parameter, value) pairs of `pairs`.
    pub(super) fn one(pairs: impl IntoIterator<Item = (String, Value)>) -> Block {
        let (names, row) = pairs.into_iter().unzip();
        Block {
            names,
            rows: vec![row],
        }
    }

    /// The (parameter, value) pairs of row `i`.
    pub(super) fn pairs(&self, i: usize) -> impl Iterator<Item = (&String, &Value)> + '_ {
        self.names.iter().zip(&self.rows[i])
    }
}

/// The parameter assignments of a grid, case by case: the cartesian product
/// of the axes (first axis slowest), then the explicit cases.
#[derive(Debug, Clone)]
pub(super) struct Assignments {
    /// The axes.
    axes: Vec<Block>,
    /// Number of cases of the product (0 when there are only explicit cases).
    product: usize,
    /// The blocks of explicit cases, in order.
    explicit: Vec<Block>,
    /// The index (among explicit cases) of each block's first row.
    starts: Vec<usize>,
    /// Number of explicit cases.
    n_explicit: usize,
}

impl Assignments {
    pub(super) fn new(axes: Vec<Block>, explicit: Vec<Block>) -> Assignments {
        let product = if axes.is_empty() && !explicit.is_empty() {
            0
        } else {
            axes.iter().map(|a| a.rows.len()).product()
        };
        let mut starts = Vec::with_capacity(explicit.len());
        let mut n_explicit = 0;
        for b in &explicit {
            starts.push(n_explicit);
            n_explicit += b.rows.len();
        }
        Assignments {
            axes,
            product,
            explicit,
            starts,
            n_explicit,
        }
    }

    pub(super) fn len(&self) -> usize {
        self.product + self.n_explicit
    }

    /// The rows (of axes, or of an explicit block) that make case `index`,
    /// in axis order: the product's index in mixed radix, first axis
    /// slowest.
    fn entries(&self, index: usize) -> impl Iterator<Item = (&Block, usize)> + '_ {
        let explicit = index.checked_sub(self.product).map(|i| {
            let b = self.starts.partition_point(|&s| s <= i) - 1;
            (&self.explicit[b], i - self.starts[b])
        });
        let mut stride = self.product;
        let product = self
            .axes
            .iter()
            .filter(move |_| index < self.product)
            .map(move |axis| {
                let n = axis.rows.len();
                stride /= n;
                (axis, (index / stride) % n)
            });
        explicit.into_iter().chain(product)
    }

    /// The value case `index` gives parameter `name`, if any.
    pub(super) fn value(&self, index: usize, name: &str) -> Option<&Value> {
        self.entries(index)
            .find_map(|(b, i)| b.pairs(i).find(|(n, _)| *n == name).map(|p| p.1))
    }

    /// The (parameter, value) pairs of case `index`, in axis order.
    pub(super) fn get(&self, index: usize) -> Vec<(String, Value)> {
        self.entries(index)
            .flat_map(|(b, i)| b.pairs(i).map(|(n, v)| (n.clone(), v.clone())))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(names: &[&str], rows: &[&[i64]]) -> Block {
        Block {
            names: names.iter().map(|s| s.to_string()).collect(),
            rows: rows
                .iter()
                .map(|r| r.iter().map(|&v| Value::Integer(v)).collect())
                .collect(),
        }
    }

    fn show(a: &Assignments, i: usize) -> String {
        a.get(i)
            .iter()
            .map(|(n, v)| format!("{n}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Mixed radix over the axes, first slowest; then the explicit blocks,
    /// each row by row.
    #[test]
    fn cases_are_the_product_then_the_explicit_rows() {
        let a = Assignments::new(
            vec![
                block(&["a"], &[&[1], &[2]]),
                block(&["b", "c"], &[&[3, 4], &[5, 6], &[7, 8]]),
            ],
            vec![
                block(&["d"], &[&[9]]),
                block(&["e", "f"], &[&[10, 11], &[12, 13]]),
            ],
        );
        assert_eq!(a.len(), 9);
        let got: Vec<String> = (0..9).map(|i| show(&a, i)).collect();
        assert_eq!(
            got,
            [
                "a=1 b=3 c=4",
                "a=1 b=5 c=6",
                "a=1 b=7 c=8",
                "a=2 b=3 c=4",
                "a=2 b=5 c=6",
                "a=2 b=7 c=8",
                "d=9",
                "e=10 f=11",
                "e=12 f=13",
            ]
        );
        assert_eq!(a.value(4, "c"), Some(&Value::Integer(6)));
        assert_eq!(a.value(8, "f"), Some(&Value::Integer(13)));
        assert_eq!(a.value(8, "a"), None);
        // explicit cases only: no product case
        let only = Assignments::new(Vec::new(), vec![block(&["d"], &[&[1], &[2]])]);
        assert_eq!(only.len(), 2);
        assert_eq!(show(&only, 1), "d=2");
    }
}
