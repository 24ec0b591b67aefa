//! Generated axis values: `values = { linspace = [a, b, n] }` and
//! `values = { logspace = [a, b, n] }`, and how a generated number becomes
//! a parameter's value (its declared kind decides: an integer parameter
//! takes whole numbers only).

use super::params::{self, Kind};
use super::MAX_CASES;
use toml::Value;

/// A generated number within this relative distance of a whole number is
/// that whole number (floating-point error of `a·(b/a)^t`, not rounding:
/// any other fraction is refused for an integer parameter).
pub const WHOLE_TOLERANCE: f64 = 1e-9;

/// The rule of `linspace`, as messages quote it.
const LINSPACE_RULE: &str = "[a, b, n]: n evenly spaced values from a to b, both included \
     (a and b finite numbers, n a whole number ≥ 1; n = 1 gives [a])";
/// The rule of `logspace`, as messages quote it.
const LOGSPACE_RULE: &str = "[a, b, n]: n values from a to b, both included, with a constant \
     ratio (the endpoint values a > 0 and b > 0 themselves, not exponents: like numpy.geomspace; \
     n a whole number ≥ 1; n = 1 gives [a])";

/// The values of one axis: the list as written, or the generated
/// linspace/logspace values, typed by the declaration of parameter `name`
/// (`None` for a zipped axis, which takes rows of values only).
pub(super) fn axis_values(name: Option<&str>, values: &Value) -> Result<Vec<Value>, String> {
    match values {
        Value::Array(list) => Ok(list.clone()),
        Value::Table(t) if t.len() == 1 => {
            let (key, spec) = t.iter().next().expect("one entry");
            let log = match key.as_str() {
                "linspace" => false,
                "logspace" => true,
                _ => return Err(values_rule(values)),
            };
            let Some(name) = name else {
                return Err(format!(
                    "values.{key}: a zipped axis takes rows of values, one per parameter; \
                     give linspace and logspace to a single-parameter axis"
                ));
            };
            let (a, b, n) = spec_of(key, spec, log)?;
            spaced(a, b, n, log)
                .into_iter()
                .map(|x| typed(name, x).map_err(|m| format!("values.{key}: {m}")))
                .collect()
        }
        _ => Err(values_rule(values)),
    }
}

/// How many values `values` gives, if it is well formed (no value is made).
pub(super) fn count(values: &Value) -> Option<usize> {
    match values {
        Value::Array(list) => Some(list.len()),
        Value::Table(t) => t
            .get("linspace")
            .or_else(|| t.get("logspace"))
            .and_then(Value::as_array)
            .and_then(|s| s.get(2))
            .and_then(Value::as_integer)
            .map(|n| n.clamp(0, i64::MAX) as usize),
        _ => None,
    }
}

fn values_rule(got: &Value) -> String {
    format!(
        "values: must be a list, {{ linspace = [a, b, n] }} or {{ logspace = [a, b, n] }} (got {})",
        short(got)
    )
}

/// `got`, cut for a message.
fn short(v: &Value) -> String {
    flexlink_solver::error::clip(&v.to_string(), 80)
}

/// The endpoints and count of a linspace/logspace, checked.
fn spec_of(key: &str, spec: &Value, log: bool) -> Result<(f64, f64, usize), String> {
    let rule = if log { LOGSPACE_RULE } else { LINSPACE_RULE };
    let bad = || format!("values.{key}: must be {rule} (got {})", short(spec));
    let s = spec.as_array().filter(|s| s.len() == 3).ok_or_else(bad)?;
    let num = |v: &Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let (a, b) = match (num(&s[0]), num(&s[1])) {
        (Some(a), Some(b)) if a.is_finite() && b.is_finite() => (a, b),
        _ => return Err(bad()),
    };
    let n = s[2].as_integer().filter(|&n| n >= 1).ok_or_else(bad)?;
    if n as u64 > MAX_CASES as u64 {
        return Err(format!(
            "values.{key}: n must be at most {MAX_CASES} (got {n})"
        ));
    }
    if log && !(a > 0.0 && b > 0.0) {
        return Err(format!(
            "values.{key}: must be {rule} (got a = {a:?}, b = {b:?})"
        ));
    }
    Ok((a, b, n as usize))
}

/// `n` values from `a` to `b`: `a + (b − a)·i/(n − 1)` (linear), or
/// `a·(b/a)^(i/(n − 1))` (log, a few units in the last place from the exact
/// value); the first is exactly `a` and the last exactly `b`.
pub fn spaced(a: f64, b: f64, n: usize, log: bool) -> Vec<f64> {
    if n == 1 {
        return vec![a];
    }
    let last = (n - 1) as f64;
    (0..n)
        .map(|i| match i {
            0 => a,
            i if i == n - 1 => b,
            i if log => a * (b / a).powf(i as f64 / last),
            i => a + (b - a) * i as f64 / last,
        })
        .collect()
}

/// Number `x` as a value of parameter `name`: a float, or for an integer
/// parameter a whole number (within [`WHOLE_TOLERANCE`]); text and bool
/// parameters take no generated number. An undeclared name gets a float
/// (the name itself is refused by the grid's checks).
pub(super) fn typed(name: &str, x: f64) -> Result<Value, String> {
    match params::declaration(name).map(|d| d.kind) {
        None | Some(Kind::Float) => Ok(Value::Float(x)),
        Some(Kind::Integer) => whole(x).map(Value::Integer).ok_or_else(|| {
            format!(
                "gives {x:?}, not a whole number; `{name}` is an integer parameter \
                 (choose a, b and n so that every value is whole)"
            )
        }),
        Some(k) => Err(format!(
            "`{name}` takes {} values; only float and integer parameters take generated numbers",
            k.name()
        )),
    }
}

/// `x` as a whole number, if it is one within [`WHOLE_TOLERANCE`] and
/// within ±2^53.
pub(super) fn whole(x: f64) -> Option<i64> {
    let r = x.round();
    let close = (x - r).abs() <= WHOLE_TOLERANCE * r.abs().max(1.0);
    (close && r.abs() <= 9_007_199_254_740_992.0).then_some(r as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toml_value(s: &str) -> Value {
        toml::from_str::<toml::Table>(&format!("v = {s}")).unwrap()["v"].clone()
    }

    /// Hand-computed: 0, 1/4, …, 1 are exact in binary; the steps of 0.0625
    /// in fifths are the nearest doubles of 0.0125, 0.025, 0.0375, 0.05.
    #[test]
    fn linspace_gives_evenly_spaced_values_with_exact_endpoints() {
        assert_eq!(spaced(0.0, 1.0, 5, false), [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(
            spaced(0.0, 0.0625, 6, false),
            [0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625]
        );
        assert_eq!(spaced(3.0, -1.0, 3, false), [3.0, 1.0, -1.0]);
        assert_eq!(spaced(2.5, 7.0, 1, false), [2.5]);
        // 0.1 + 0.2·(i/3): the last is b itself, not 0.1 + 0.2·3/3
        let v = spaced(0.1, 0.3, 4, false);
        assert_eq!(v[3], 0.3);
        assert_eq!(v[0], 0.1);
    }

    /// Geometric spacing between the endpoint values (numpy.geomspace):
    /// 1e-6 … 1e-3 in 4 values is 1e-6, 1e-5, 1e-4, 1e-3; 1 … 16 in 5 is
    /// 1, 2, 4, 8, 16; endpoints exact.
    #[test]
    fn logspace_takes_endpoint_values_not_exponents() {
        let v = spaced(1e-6, 1e-3, 4, true);
        assert_eq!((v[0], v[3]), (1e-6, 1e-3));
        for (got, want) in v.iter().zip([1e-6, 1e-5, 1e-4, 1e-3]) {
            assert!(
                (got - want).abs() <= 8.0 * f64::EPSILON * want,
                "{got} vs {want}"
            );
        }
        let v = spaced(1.0, 16.0, 5, true);
        for (got, want) in v.iter().zip([1.0, 2.0, 4.0, 8.0, 16.0]) {
            assert!(
                (got - want).abs() <= 8.0 * f64::EPSILON * want,
                "{got} vs {want}"
            );
        }
        assert_eq!(spaced(5.0, 1.0, 1, true), [5.0]);
    }

    #[test]
    fn integer_parameters_take_whole_numbers_only() {
        let ints = axis_values(
            Some("elements_per_link"),
            &toml_value("{ linspace = [2, 8, 4] }"),
        )
        .unwrap();
        assert_eq!(ints, [2, 4, 6, 8].map(Value::Integer));
        // 1, 2, 4, 8, 16 within floating-point error: whole
        let ints = axis_values(
            Some("elements_per_link"),
            &toml_value("{ logspace = [1, 16, 5] }"),
        )
        .unwrap();
        assert_eq!(ints, [1, 2, 4, 8, 16].map(Value::Integer));
        let e = axis_values(
            Some("elements_per_link"),
            &toml_value("{ linspace = [2, 8, 5] }"),
        )
        .unwrap_err();
        assert!(e.contains("gives 3.5, not a whole number"), "{e}");
        assert!(e.contains("integer parameter"), "{e}");
        let e =
            axis_values(Some("formulation"), &toml_value("{ linspace = [0, 1, 2] }")).unwrap_err();
        assert!(e.contains("takes text values"), "{e}");
        // floats stay floats, even from integer endpoints
        let f = axis_values(Some("ea"), &toml_value("{ linspace = [1, 3, 3] }")).unwrap();
        assert_eq!(f, [1.0, 2.0, 3.0].map(Value::Float));
    }

    #[test]
    fn malformed_specs_are_refused_with_the_rule() {
        let err = |s: &str| axis_values(Some("ea"), &toml_value(s)).unwrap_err();
        for (spec, needle) in [
            (
                "{ linspace = [0, 1] }",
                "values.linspace: must be [a, b, n]",
            ),
            ("{ linspace = [0, 1, 0] }", "n a whole number ≥ 1"),
            ("{ linspace = [0, 1, 2.0] }", "values.linspace: must be"),
            ("{ linspace = [0, \"x\", 2] }", "values.linspace: must be"),
            ("{ linspace = [0, nan, 2] }", "values.linspace: must be"),
            (
                "{ linspace = [0, 1, 2000000] }",
                "n must be at most 1000000",
            ),
            (
                "{ logspace = [0, 1, 3] }",
                "not exponents: like numpy.geomspace",
            ),
            ("{ logspace = [1, -1, 3] }", "got a = 1.0, b = -1.0"),
            (
                "{ geomspace = [1, 2, 3] }",
                "values: must be a list, { linspace",
            ),
            (
                "{ linspace = [0, 1, 2], logspace = [1, 2, 2] }",
                "values: must be a list",
            ),
            ("5", "values: must be a list"),
        ] {
            let e = err(spec);
            assert!(e.contains(needle), "{spec}: {e}");
        }
        let e = axis_values(None, &toml_value("{ linspace = [0, 1, 2] }")).unwrap_err();
        assert!(e.contains("a zipped axis takes rows"), "{e}");
    }

    #[test]
    fn whole_numbers_within_the_tolerance() {
        assert_eq!(whole(4.0), Some(4));
        assert_eq!(whole(2.0000000000000004), Some(2));
        assert_eq!(whole(-3.0), Some(-3));
        assert_eq!(whole(3.5), None);
        assert_eq!(whole(4.000001), None);
        assert_eq!(whole(1e300), None);
    }
}
