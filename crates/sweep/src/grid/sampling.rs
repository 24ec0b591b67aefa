//! `[sampling]`: `n` cases drawn from per-parameter ranges, by a seeded
//! random, Latin-hypercube or Sobol design; the same file gives the same
//! points (and so the same case ids) on every run and machine.
//!
//! Each case is a point `u` of the unit cube `[0, 1)^d` (one dimension per
//! `[[sampling.parameter]]`, in order), mapped to each range:
//!
//! * `random`: every coordinate from a ChaCha8 stream seeded with `seed`
//!   (`rand_chacha`), case by case, parameter by parameter;
//! * `latin_hypercube`: per parameter, a random permutation `π` of the `n`
//!   strata (`rand`'s shuffle on the same stream) and a uniform offset in
//!   each: `u_i = (π(i) + r_i)/n`, so each of the `n` strata
//!   `[j/n, (j+1)/n)` of every parameter holds exactly one case;
//! * `sobol`: the Owen-scrambled Sobol sequence of `sobol_burley` seeded
//!   with `seed` (at most 65536 cases and 256 parameters); with `n = 2^k`
//!   every dyadic interval `[j/2^k, (j+1)/2^k)` of every parameter holds
//!   exactly one case.
//!
//! A float parameter takes `min + (max − min)·u` (`scale = "linear"`) or
//! `min·(max/min)^u` (`scale = "log"`, `min > 0`); an integer parameter
//! takes `min + ⌊u·(max − min + 1)⌋`, each whole number from `min` to
//! `max` equally likely (linear scale only).

use super::assign::Block;
use super::params::{self, Kind};
use super::MAX_CASES;
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Value;

/// Most cases of a Sobol design (`sobol_burley`'s sequence length).
pub const MAX_SOBOL_CASES: usize = 1 << 16;
/// Most parameters of a Sobol design (`sobol_burley`'s dimensions).
pub const MAX_SOBOL_PARAMETERS: usize = sobol_burley::NUM_DIMENSIONS as usize;
/// Largest seed (seeds are 32-bit: `sobol_burley` takes a `u32`).
pub const MAX_SEED: i64 = u32::MAX as i64;

/// `[sampling]`.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SamplingSection {
    /// `"random"`, `"latin_hypercube"` or `"sobol"`.
    pub kind: String,
    /// Number of sampled points (cases before any `[[axis]]` product).
    pub n: i64,
    /// Seed, 0 to 4294967295.
    pub seed: i64,
    /// The sampled parameters and their ranges.
    #[serde(default)]
    pub parameter: Vec<SampledParameter>,
}

/// `[[sampling.parameter]]`: one sampled parameter and its range, in the
/// parameter's own unit.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SampledParameter {
    /// Parameter name (as on an axis).
    pub name: String,
    /// Lower end of the range (included).
    pub min: f64,
    /// Upper end of the range (included for integers; floats reach it only
    /// by rounding).
    pub max: f64,
    /// `"linear"` (default) or `"log"`.
    #[serde(default)]
    pub scale: Option<String>,
}

/// The design kinds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Design {
    /// Independent uniform points.
    Random,
    /// One point per stratum of each parameter.
    LatinHypercube,
    /// Owen-scrambled Sobol points.
    Sobol,
}

/// How one parameter maps a unit coordinate to its value.
#[derive(Clone, Copy, Debug)]
enum Map {
    Linear(f64, f64),
    Log(f64, f64),
    Integers(i64, i64),
}

/// Checks `[sampling]` and draws its points: one block whose rows are the
/// cases; or every broken rule, each a message naming its field.
pub(super) fn design(s: &SamplingSection) -> Result<Block, Vec<String>> {
    let mut problems = Vec::new();
    let kind = match s.kind.as_str() {
        "random" => Some(Design::Random),
        "latin_hypercube" => Some(Design::LatinHypercube),
        "sobol" => Some(Design::Sobol),
        k => {
            problems.push(format!(
                "sampling.kind: must be one of \"random\", \"latin_hypercube\", \"sobol\" (got \"{}\")",
                flexlink_solver::error::clip(k, 40).escape_debug()
            ));
            None
        }
    };
    let max_n = if kind == Some(Design::Sobol) {
        MAX_SOBOL_CASES
    } else {
        MAX_CASES
    };
    if !(1..=max_n as i64).contains(&s.n) {
        let which = if max_n == MAX_CASES { "" } else { " for sobol" };
        problems.push(format!(
            "sampling.n: must be 1 to {max_n}{which} (got {})",
            s.n
        ));
    }
    if !(0..=MAX_SEED).contains(&s.seed) {
        problems.push(format!(
            "sampling.seed: must be a whole number from 0 to {MAX_SEED} (got {})",
            s.seed
        ));
    }
    let maps = maps(s, kind, &mut problems);
    match kind {
        Some(kind) if problems.is_empty() => {
            Ok(points(kind, s.n as usize, s.seed as u32, s, &maps))
        }
        _ => Err(problems),
    }
}

/// Each parameter's map, checking names, ranges and scales.
fn maps(s: &SamplingSection, kind: Option<Design>, problems: &mut Vec<String>) -> Vec<Map> {
    if s.parameter.is_empty() {
        problems.push("sampling: give at least one [[sampling.parameter]] (name, min, max)".into());
    }
    if kind == Some(Design::Sobol) && s.parameter.len() > MAX_SOBOL_PARAMETERS {
        problems.push(format!(
            "sampling: a sobol design takes at most {MAX_SOBOL_PARAMETERS} parameters (got {})",
            s.parameter.len()
        ));
    }
    let mut out = Vec::new();
    for (k, p) in s.parameter.iter().enumerate() {
        let label = format!(
            "sampling.parameter[{}] ({})",
            k + 1,
            flexlink_solver::error::clip(&p.name, 100)
        );
        if s.parameter[..k].iter().any(|q| q.name == p.name) {
            problems.push(format!("{label}: the parameter is sampled twice"));
            continue;
        }
        match map_of(p) {
            Ok(m) => out.push(m),
            Err(m) => problems.push(format!("{label}: {m}")),
        }
    }
    out
}

/// The map of one parameter, or why its range is refused.
fn map_of(p: &SampledParameter) -> Result<Map, String> {
    let (min, max) = (p.min, p.max);
    if !(min.is_finite() && max.is_finite() && min < max) {
        return Err(format!(
            "min and max must be finite numbers with min < max (got min = {min:?}, max = {max:?})"
        ));
    }
    let log = match p.scale.as_deref() {
        None | Some("linear") => false,
        Some("log") => true,
        Some(other) => {
            return Err(format!(
                "scale: must be \"linear\" or \"log\" (got \"{}\")",
                flexlink_solver::error::clip(other, 40).escape_debug()
            ))
        }
    };
    match params::declaration(&p.name).map(|d| d.kind) {
        None | Some(Kind::Float) if log => {
            if min > 0.0 {
                Ok(Map::Log(min, max))
            } else {
                Err(format!("scale = \"log\" needs min > 0 (got min = {min:?})"))
            }
        }
        None | Some(Kind::Float) => Ok(Map::Linear(min, max)),
        Some(Kind::Integer) if log => Err(format!(
            "`{}` is an integer parameter: its range is sampled on a linear scale only",
            p.name
        )),
        Some(Kind::Integer) => match (super::design::whole(min), super::design::whole(max)) {
            (Some(a), Some(b)) if a as f64 == min && b as f64 == max => Ok(Map::Integers(a, b)),
            _ => Err(format!(
                "`{}` is an integer parameter: min and max must be whole numbers \
                 (got min = {min:?}, max = {max:?})",
                p.name
            )),
        },
        Some(k) => Err(format!(
            "`{}` takes {} values; only float and integer parameters can be sampled",
            p.name,
            k.name()
        )),
    }
}

/// The `n` cases of a checked design.
fn points(kind: Design, n: usize, seed: u32, s: &SamplingSection, maps: &[Map]) -> Block {
    let d = maps.len();
    let unit = unit_points(kind, n, d, seed);
    let rows = unit
        .chunks(d)
        .map(|u| u.iter().zip(maps).map(|(&x, m)| m.value(x)).collect())
        .collect();
    Block {
        names: s.parameter.iter().map(|p| p.name.clone()).collect(),
        rows,
    }
}

/// The design's points in `[0, 1)^d`, row by row (`n·d` numbers).
pub fn unit_points(kind: Design, n: usize, d: usize, seed: u32) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed as u64);
    match kind {
        Design::Random => (0..n * d).map(|_| rng.random::<f64>()).collect(),
        Design::LatinHypercube => {
            let mut u = vec![0.0; n * d];
            let mut perm: Vec<usize> = (0..n).collect();
            for j in 0..d {
                perm.shuffle(&mut rng);
                for (i, &stratum) in perm.iter().enumerate() {
                    u[i * d + j] = in_stratum(stratum, rng.random::<f64>(), n);
                }
            }
            u
        }
        Design::Sobol => (0..n * d)
            .map(|k| sobol_burley::sample((k / d) as u32, (k % d) as u32, seed) as f64)
            .collect(),
    }
}

/// `(j + r)/n` for `r` in `[0, 1)`, kept below `(j + 1)/n` when rounding
/// would reach it, so the point stays in its stratum.
fn in_stratum(j: usize, r: f64, n: usize) -> f64 {
    let (x, top) = ((j as f64 + r) / n as f64, (j + 1) as f64 / n as f64);
    if x < top {
        x
    } else {
        f64::from_bits(top.to_bits() - 1)
    }
}

impl Map {
    /// The parameter's value at unit coordinate `u` in `[0, 1)`.
    fn value(self, u: f64) -> Value {
        match self {
            Map::Linear(a, b) => Value::Float((a + (b - a) * u).clamp(a, b)),
            Map::Log(a, b) => Value::Float((a.ln() + (b.ln() - a.ln()) * u).exp().clamp(a, b)),
            Map::Integers(a, b) => {
                let span = (b - a + 1) as f64;
                Value::Integer((a + (u * span).floor() as i64).min(b))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section(
        kind: &str,
        n: i64,
        seed: i64,
        params: &[(&str, f64, f64, Option<&str>)],
    ) -> SamplingSection {
        SamplingSection {
            kind: kind.into(),
            n,
            seed,
            parameter: params
                .iter()
                .map(|&(name, min, max, scale)| SampledParameter {
                    name: name.into(),
                    min,
                    max,
                    scale: scale.map(str::to_string),
                })
                .collect(),
        }
    }

    /// Latin hypercube: for every parameter, each of the n strata
    /// [j/n, (j+1)/n) holds exactly one point (n not a power of two too).
    #[test]
    fn latin_hypercube_puts_one_point_in_each_stratum() {
        for (n, d, seed) in [(1, 1, 0), (7, 3, 1), (64, 2, 7), (1000, 4, 99)] {
            let u = unit_points(Design::LatinHypercube, n, d, seed);
            for j in 0..d {
                let mut count = vec![0; n];
                for i in 0..n {
                    let x = u[i * d + j];
                    assert!((0.0..1.0).contains(&x), "{x}");
                    count[(x * n as f64).floor() as usize] += 1;
                }
                assert!(count.iter().all(|&c| c == 1), "n {n} dim {j}: {count:?}");
            }
        }
        // a point at the top of its stratum stays in it
        assert!(in_stratum(2, 1.0 - f64::EPSILON / 4.0, 3) < 1.0);
        assert!(in_stratum(0, 0.9999999999999999, 49) < 1.0 / 49.0);
    }

    /// Sobol with n = 2^k: each dyadic interval of length 2^-k of every
    /// parameter holds exactly one point, and the first two parameters form
    /// a (0, k, 2)-net: each of the 2^k boxes 2^-a × 2^-(k−a) holds one point.
    #[test]
    fn sobol_points_are_stratified_in_dyadic_intervals() {
        for (k, seed) in [(0u32, 0u32), (4, 7), (8, 12345), (12, 4_000_000_000)] {
            let n = 1usize << k;
            let d = 5;
            let u = unit_points(Design::Sobol, n, d, seed);
            for j in 0..d {
                let mut count = vec![0; n];
                for i in 0..n {
                    let x = u[i * d + j];
                    assert!((0.0..1.0).contains(&x), "{x}");
                    count[(x * n as f64) as usize] += 1;
                }
                assert!(count.iter().all(|&c| c == 1), "k {k} dim {j}");
            }
            for a in 0..=k {
                let (na, nb) = (1usize << a, 1usize << (k - a));
                let mut count = vec![0; n];
                for i in 0..n {
                    let (x, y) = (u[i * d], u[i * d + 1]);
                    count[(x * na as f64) as usize * nb + (y * nb as f64) as usize] += 1;
                }
                assert!(
                    count.iter().all(|&c| c == 1),
                    "k {k} box 2^-{a} × 2^-{}",
                    k - a
                );
            }
        }
    }

    /// A random design is not stratified (what the tests above would
    /// catch): 64 uniform points leave some of 64 strata empty.
    #[test]
    fn random_points_are_seeded_uniform_numbers() {
        let u = unit_points(Design::Random, 64, 1, 3);
        let mut count = [0; 64];
        for x in &u {
            assert!((0.0..1.0).contains(x));
            count[(x * 64.0) as usize] += 1;
        }
        assert!(count.contains(&0));
        assert_eq!(u, unit_points(Design::Random, 64, 1, 3));
        assert_ne!(u, unit_points(Design::Random, 64, 1, 4));
        // the stream is ChaCha8 seeded from the seed: its first number
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        assert_eq!(u[0], rng.random::<f64>());
    }

    #[test]
    fn values_stay_in_their_ranges_and_integers_are_equally_likely() {
        let s = section(
            "latin_hypercube",
            300,
            5,
            &[
                ("ea", 1e7, 1e9, Some("log")),
                ("elements_per_link", 2.0, 4.0, None),
                ("rigid_ratio", 0.0, 0.0625, Some("linear")),
            ],
        );
        let b = design(&s).unwrap();
        assert_eq!(b.names, ["ea", "elements_per_link", "rigid_ratio"]);
        let mut ints = [0; 3];
        let mut low_decade = 0;
        for row in &b.rows {
            let ea = row[0].as_float().unwrap();
            assert!((1e7..=1e9).contains(&ea), "{ea}");
            low_decade += (ea < 1e8) as usize;
            ints[(row[1].as_integer().unwrap() - 2) as usize] += 1;
            let r = row[2].as_float().unwrap();
            assert!((0.0..=0.0625).contains(&r), "{r}");
        }
        // Latin hypercube over 300 strata: exactly 100 of each integer,
        // and half the points in the lower decade of a log range
        assert_eq!(ints, [100, 100, 100]);
        assert_eq!(low_decade, 150);
    }

    #[test]
    fn broken_rules_are_each_named() {
        let e = |s: SamplingSection| design(&s).unwrap_err().join("\n");
        let ok = [("ea", 1e7, 2e7, None)];
        for (s, needle) in [
            (section("grid", 4, 0, &ok), "sampling.kind: must be one of \"random\", \"latin_hypercube\", \"sobol\" (got \"grid\")"),
            (section("random", 0, 0, &ok), "sampling.n: must be 1 to 1000000 (got 0)"),
            (section("sobol", 65537, 0, &ok), "sampling.n: must be 1 to 65536 for sobol (got 65537)"),
            (section("random", 4, -1, &ok), "sampling.seed: must be a whole number from 0 to 4294967295 (got -1)"),
            (section("random", 4, 1 << 32, &ok), "sampling.seed"),
            (section("random", 4, 0, &[]), "give at least one [[sampling.parameter]]"),
            (section("random", 4, 0, &[("ea", 2e7, 1e7, None)]), "sampling.parameter[1] (ea): min and max must be finite numbers with min < max"),
            (section("random", 4, 0, &[("ea", 0.0, f64::INFINITY, None)]), "min < max"),
            (section("random", 4, 0, &[("ea", 0.0, 1.0, Some("log"))]), "scale = \"log\" needs min > 0"),
            (section("random", 4, 0, &[("ea", 1.0, 2.0, Some("ln"))]), "scale: must be \"linear\" or \"log\" (got \"ln\")"),
            (section("random", 4, 0, &[("elements_per_link", 2.0, 4.5, None)]), "integer parameter: min and max must be whole numbers"),
            (section("random", 4, 0, &[("elements_per_link", 2.0, 8.0, Some("log"))]), "linear scale only"),
            (section("random", 4, 0, &[("support", 0.0, 1.0, None)]), "`support` takes text values"),
            (section("random", 4, 0, &[("ea", 1.0, 2.0, None), ("ea", 1.0, 3.0, None)]), "sampling.parameter[2] (ea): the parameter is sampled twice"),
        ] {
            let got = e(s);
            assert!(got.contains(needle), "{needle}: {got}");
        }
    }
}
