//! Grid designs: generated axis values (linspace, logspace), `[sampling]`
//! (random, Latin hypercube, Sobol) and `[cases]` files (CSV, Parquet), as
//! a grid file gives them: the values, the ids, the rules and messages.

use crate::common::{grid_scenario, write};
use flexlink_sweep::grid::{Case, Plan};
use std::path::Path;
use std::sync::Arc;
use toml::Value;

fn tmpdir(name: &str) -> std::path::PathBuf {
    crate::common::tmpdir("designs", name)
}

/// A grid of `body` on the inline Table I cantilever (0.01 s).
fn grid(body: &str) -> String {
    format!(
        "[grid]\nname = \"designs\"\n{}\n{body}\n",
        grid_scenario(0.01, 1e-4)
    )
}

fn plan(body: &str) -> Plan {
    Plan::from_str(&grid(body), "designs.toml", Path::new(".")).unwrap_or_else(|e| panic!("{e}"))
}

/// The grid error of `body` (in folder `dir`) as text, which names the
/// grid file first.
fn refused_in(body: &str, dir: &Path) -> String {
    match Plan::from_str(&grid(body), "designs.toml", dir) {
        Ok(p) => panic!("accepted, {} cases", p.cases.len()),
        Err(e) => {
            let e = e.to_string();
            assert!(e.starts_with("designs.toml: invalid grid:\n  - "), "{e}");
            e
        }
    }
}

fn refused(body: &str) -> String {
    refused_in(body, Path::new("."))
}

fn ids(p: &Plan) -> Vec<String> {
    p.cases.iter().map(|c| c.id.clone()).collect()
}

fn float(p: &Plan, c: &Case, name: &str) -> f64 {
    p.param(c, name)
        .and_then(Value::as_float)
        .unwrap_or_else(|| panic!("{name} of case {} is no float", c.index))
}

fn axis(name: &str, values: &str) -> String {
    format!("[[axis]]\nparameter = \"{name}\"\nvalues = {values}\n")
}

/// linspace gives the hand-computed values 0, 0.0125, …, 0.0625 (the
/// nearest doubles of the decimals: the same case ids as the list written
/// out), logspace 1e-5, 1e-4, 1e-3 between its endpoint values (not
/// exponents), with exact endpoints.
#[test]
fn linspace_and_logspace_give_the_hand_computed_values() {
    let generated = plan(&axis("rigid_ratio", "{ linspace = [0.0, 0.0625, 6] }"));
    let written = plan(&axis(
        "rigid_ratio",
        "[0.0, 0.0125, 0.025, 0.0375, 0.05, 0.0625]",
    ));
    assert_eq!(ids(&generated), ids(&written));
    assert_eq!(generated.hash, written.hash);

    let p = plan(&axis("beta", "{ logspace = [1e-5, 1e-3, 3] }"));
    let beta: Vec<f64> = p.cases.iter().map(|c| float(&p, c, "beta")).collect();
    assert_eq!(beta.len(), 3);
    assert_eq!((beta[0], beta[2]), (1e-5, 1e-3));
    assert!(
        (beta[1] - 1e-4).abs() <= 1e-4 * 8.0 * f64::EPSILON,
        "{beta:?}"
    );

    // n = 1 gives [a]; an integer parameter gets integers
    let p = plan(&axis("ea", "{ linspace = [1.8e7, 3.6e7, 1] }"));
    assert_eq!(p.cases.len(), 1);
    assert_eq!(float(&p, &p.cases[0], "ea"), 1.8e7);
    let p = plan(&axis("elements_per_link", "{ linspace = [2, 8, 4] }"));
    let e: Vec<i64> = p
        .cases
        .iter()
        .map(|c| {
            p.param(c, "elements_per_link")
                .unwrap()
                .as_integer()
                .unwrap()
        })
        .collect();
    assert_eq!(e, [2, 4, 6, 8]);
    assert_eq!(p.resolve(&p.cases[3]).model.mesh.elements.len(), 8);
}

#[test]
fn generated_values_break_no_rule_silently() {
    for (body, needle) in [
        (
            axis("elements_per_link", "{ linspace = [2, 8, 5] }"),
            "axis[1] (elements_per_link): values.linspace: gives 3.5, not a whole number; `elements_per_link` is an integer parameter",
        ),
        (
            axis("ea", "{ logspace = [0.0, 1e9, 3] }"),
            "axis[1] (ea): values.logspace: must be [a, b, n]: n values from a to b, both included, with a constant ratio (the endpoint values a > 0 and b > 0 themselves, not exponents: like numpy.geomspace",
        ),
        (
            axis("ea", "{ linspace = [1e7, 2e7] }"),
            "axis[1] (ea): values.linspace: must be [a, b, n]",
        ),
        (
            axis("ea", "{ range = [1e7, 2e7, 3] }"),
            "axis[1] (ea): values: must be a list, { linspace = [a, b, n] } or { logspace = [a, b, n] }",
        ),
        (
            "[[axis]]\nparameters = [\"ea\", \"ei\"]\nvalues = { linspace = [1, 2, 3] }\n".into(),
            "axis[1] (ea, ei): values.linspace: a zipped axis takes rows of values",
        ),
        (
            format!(
                "{}{}",
                axis("ea", "{ linspace = [1e7, 2e7, 1000] }"),
                axis("ei", "{ linspace = [1, 2, 1001] }")
            ),
            "the grid has 1.001e6 cases; at most 1000000 are allowed",
        ),
    ] {
        let e = refused(&body);
        assert!(e.contains(needle), "{needle}\n{e}");
    }
}

fn sampling(kind: &str, n: usize, seed: u64, params: &str) -> String {
    format!("[sampling]\nkind = \"{kind}\"\nn = {n}\nseed = {seed}\n{params}")
}

fn range(name: &str, min: f64, max: f64, extra: &str) -> String {
    format!("[[sampling.parameter]]\nname = \"{name}\"\nmin = {min:?}\nmax = {max:?}\n{extra}\n")
}

/// Two ranges: the rigid ratio (0 to 1/16, linear) and EA (1e7 to 1e9 N,
/// log).
fn two_ranges() -> String {
    range("rigid_ratio", 0.0, 0.0625, "") + &range("ea", 1e7, 1e9, "scale = \"log\"")
}

/// The same file gives the same cases and ids on every run; another seed
/// other points (no id in common); every value inside its range.
#[test]
fn sampled_cases_are_determined_by_the_seed_and_stay_in_range() {
    for kind in ["random", "latin_hypercube", "sobol"] {
        let a = plan(&sampling(kind, 16, 7, &two_ranges()));
        let b = plan(&sampling(kind, 16, 7, &two_ranges()));
        let c = plan(&sampling(kind, 16, 8, &two_ranges()));
        assert_eq!(a.cases.len(), 16, "{kind}");
        assert_eq!(ids(&a), ids(&b), "{kind}");
        assert_eq!(a.hash, b.hash, "{kind}");
        assert!(ids(&c).iter().all(|id| !ids(&a).contains(id)), "{kind}");
        for case in &a.cases {
            let r = float(&a, case, "rigid_ratio");
            let ea = float(&a, case, "ea");
            assert!((0.0..=0.0625).contains(&r), "{kind}: {r}");
            assert!((1e7..=1e9).contains(&ea), "{kind}: {ea}");
        }
    }
}

/// The stratum (of `n` equal ones over the range, on the range's scale)
/// of each case's value of `name`.
fn strata(p: &Plan, name: &str, n: usize, lo: f64, hi: f64, log: bool) -> Vec<usize> {
    let mut count = vec![0; n];
    for c in &p.cases {
        let v = float(p, c, name);
        let u = if log {
            (v / lo).ln() / (hi / lo).ln()
        } else {
            (v - lo) / (hi - lo)
        };
        count[((u * n as f64) as usize).min(n - 1)] += 1;
    }
    count
}

/// Latin hypercube: each of the n strata of each parameter holds exactly
/// one case (the design's defining property).
#[test]
fn latin_hypercube_cases_fill_every_stratum_once() {
    for n in [5, 16, 50] {
        let p = plan(&sampling("latin_hypercube", n, 3, &two_ranges()));
        assert_eq!(strata(&p, "rigid_ratio", n, 0.0, 0.0625, false), vec![1; n]);
        // log scale: strata of equal ratio; 1e9/1e7 in 5 strata of 10^0.4 each
        let ea = strata(&p, "ea", n, 1e7, 1e9, true);
        assert_eq!(ea, vec![1; n], "n {n}");
    }
    // a random design of 16 points leaves some stratum empty (seed 3)
    let p = plan(&sampling("random", 16, 3, &two_ranges()));
    assert!(strata(&p, "rigid_ratio", 16, 0.0, 0.0625, false).contains(&0));
}

/// Sobol with n = 2^k: each dyadic interval of length 2^-k of each range
/// holds exactly one case, for several k and seeds.
#[test]
fn sobol_cases_fill_every_dyadic_interval_once() {
    for (k, seed) in [(3, 0), (5, 7), (7, 123456)] {
        let n = 1 << k;
        let p = plan(&sampling("sobol", n, seed, &two_ranges()));
        // 0.0625 = 2^-4: v/0.0625 is exact, so the stratum is exact
        assert_eq!(strata(&p, "rigid_ratio", n, 0.0, 0.0625, false), vec![1; n]);
    }
}

/// Integer parameters: min..=max, `min + ⌊u·(max − min + 1)⌋`; a Latin
/// hypercube of 8 over 2..=5 gives each of the 4 integers exactly twice.
#[test]
fn integer_parameters_are_sampled_as_whole_numbers_equally_often() {
    let p = plan(&sampling(
        "latin_hypercube",
        8,
        11,
        &(range("elements_per_link", 2.0, 5.0, "") + &range("rigid_ratio", 0.0, 0.05, "")),
    ));
    let mut count = [0; 4];
    for c in &p.cases {
        let e = p.param(c, "elements_per_link").unwrap();
        assert!(e.is_integer(), "{e}");
        count[(e.as_integer().unwrap() - 2) as usize] += 1;
    }
    assert_eq!(count, [2, 2, 2, 2]);
    for (params, needle) in [
        (
            range("elements_per_link", 2.0, 5.5, ""),
            "sampling.parameter[1] (elements_per_link): `elements_per_link` is an integer parameter: min and max must be whole numbers (got min = 2.0, max = 5.5)",
        ),
        (
            range("elements_per_link", 2.0, 8.0, "scale = \"log\""),
            "its range is sampled on a linear scale only",
        ),
        (
            range("formulation", 0.0, 1.0, ""),
            "`formulation` takes text values; only float and integer parameters can be sampled",
        ),
    ] {
        let e = refused(&sampling("random", 4, 0, &params));
        assert!(e.contains(needle), "{needle}\n{e}");
    }
}

/// The sampled points are one more axis, after the `[[axis]]` list (so the
/// fastest), then the explicit cases: 2 element counts × 3 points + 1.
#[test]
fn sampling_is_the_last_axis_of_the_product() {
    let body = format!(
        "{}{}[[case]]\nrigid_ratio = 0.01\n",
        axis("elements_per_link", "[2, 4]"),
        sampling("sobol", 3, 1, &range("rigid_ratio", 0.0, 0.0625, ""))
    );
    let p = plan(&body);
    assert_eq!(p.cases.len(), 7);
    assert_eq!(p.param_names, ["elements_per_link", "rigid_ratio"]);
    let e = |i: usize| {
        p.param(&p.cases[i], "elements_per_link")
            .and_then(Value::as_integer)
    };
    let r = |i: usize| float(&p, &p.cases[i], "rigid_ratio");
    assert_eq!(
        (0..6).map(e).collect::<Vec<_>>(),
        [2, 2, 2, 4, 4, 4].map(Some)
    );
    for i in 0..3 {
        assert_eq!(r(i), r(i + 3));
    }
    assert_ne!(r(0), r(1));
    assert_eq!((e(6), r(6)), (None, 0.01));
    // a parameter both on an axis and sampled is refused
    let e = refused(&format!(
        "{}{}",
        axis("rigid_ratio", "[0.0]"),
        sampling("random", 3, 1, &range("rigid_ratio", 0.0, 0.0625, ""))
    ));
    assert!(
        e.contains("sampling: parameter `rigid_ratio` appears in more than one axis"),
        "{e}"
    );
}

#[test]
fn sampling_settings_are_checked_before_any_case() {
    for (body, needle) in [
        (sampling("grid", 4, 0, &two_ranges()), "sampling.kind: must be one of \"random\", \"latin_hypercube\", \"sobol\" (got \"grid\")"),
        (sampling("random", 0, 0, &two_ranges()), "sampling.n: must be 1 to 1000000 (got 0)"),
        (sampling("sobol", 70000, 0, &two_ranges()), "sampling.n: must be 1 to 65536 for sobol (got 70000)"),
        (sampling("random", 4, 1 << 33, &two_ranges()), "sampling.seed: must be a whole number from 0 to 4294967295 (got 8589934592)"),
        (sampling("random", 4, 0, ""), "sampling: give at least one [[sampling.parameter]] (name, min, max)"),
        (sampling("random", 4, 0, &range("ea", 2e7, 1e7, "")), "sampling.parameter[1] (ea): min and max must be finite numbers with min < max (got min = 20000000.0, max = 10000000.0)"),
        (sampling("random", 4, 0, &range("ea", 0.0, 1e7, "scale = \"log\"")), "sampling.parameter[1] (ea): scale = \"log\" needs min > 0 (got min = 0.0)"),
        (sampling("random", 4, 0, &range("stiffness", 1.0, 2.0, "")), "sampling: unknown parameter `stiffness`"),
        (sampling("random", 4, 0, &range("ea", -2.0, -1.0, "")), "link[1].ea: must be"),
        (sampling("random", 2_000_000, 0, &two_ranges()), "the grid has 2e6 cases; at most 1000000 are allowed"),
        ("[sampling]\nkind = \"random\"\nn = 4\n".into(), "missing field `seed`"),
    ] {
        let e = refused(&body);
        assert!(e.contains(needle), "{needle}\n{e}");
    }
}

/// The explicit cases the cases files below hold, as `[[case]]` tables.
const TABLES: &str = "[[case]]\nrigid_ratio = 0.0\nelements_per_link = 2\nea = 1.8e7\n\
[[case]]\nrigid_ratio = 0.03125\nelements_per_link = 4\nea = 3.6e7\n\
[[case]]\nrigid_ratio = 0.0625\nelements_per_link = 6\nea = 2e7\n";

/// A CSV file and a Parquet file of the same three cases give the same
/// case ids as `[[case]]` tables: each cell typed by its parameter (`0` in
/// a float column is the float 0.0, an integer column's `4` the integer 4).
#[test]
fn cases_files_give_the_cases_of_the_same_tables() {
    let d = tmpdir("round-trip");
    write(
        &d,
        "points.csv",
        "rigid_ratio, elements_per_link, ea\n0, 2, 1.8e7\n0.03125, 4,\"3.6e7\"\n0.0625,6,20000000\n",
    );
    write_parquet(&d.join("points.parquet"));
    let tables = plan(TABLES);
    for file in ["points.csv", "points.parquet"] {
        let body = format!("[cases]\nfile = \"{file}\"\n");
        let p = Plan::from_str(&grid(&body), "designs.toml", &d).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(p.cases.len(), 3, "{file}");
        assert_eq!(ids(&p), ids(&tables), "{file}");
        assert_eq!(p.param_names, ["rigid_ratio", "elements_per_link", "ea"]);
        let c = &p.cases[0];
        assert_eq!(
            p.param(c, "rigid_ratio"),
            Some(&Value::Float(0.0)),
            "{file}"
        );
        assert_eq!(
            p.param(c, "elements_per_link"),
            Some(&Value::Integer(2)),
            "{file}"
        );
        assert_eq!(p.resolve(&p.cases[2]).model.mesh.elements.len(), 6);
    }
    // with an axis: the file's rows come after the product, as [[case]] do
    let body = format!(
        "{}[cases]\nfile = \"points.csv\"\n",
        axis("alpha", "[0.1, 0.2]")
    );
    let p = Plan::from_str(&grid(&body), "designs.toml", &d).unwrap();
    assert_eq!(p.cases.len(), 5);
    assert_eq!(p.param(&p.cases[2], "alpha"), None);
    std::fs::remove_dir_all(&d).unwrap();
}

/// The three cases as Parquet: rigid ratio Float64, elements Int64, EA an
/// Int64 column (a float parameter takes integer columns too).
fn write_parquet(path: &Path) {
    use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch};
    let cols: Vec<(&str, ArrayRef)> = vec![
        (
            "rigid_ratio",
            Arc::new(Float64Array::from(vec![0.0, 0.03125, 0.0625])),
        ),
        (
            "elements_per_link",
            Arc::new(Int64Array::from(vec![2, 4, 6])),
        ),
        (
            "ea",
            Arc::new(Int64Array::from(vec![18_000_000, 36_000_000, 20_000_000])),
        ),
    ];
    let batch = RecordBatch::try_from_iter(cols).unwrap();
    let f = std::fs::File::create(path).unwrap();
    let mut w = parquet::arrow::ArrowWriter::try_new(f, batch.schema(), None).unwrap();
    w.write(&batch).unwrap();
    w.close().unwrap();
}

/// Every bad cases file names the file, the line (or row) and column, and
/// the rule.
#[test]
fn bad_cases_files_name_the_file_the_place_and_the_rule() {
    let d = tmpdir("bad-files");
    let p = |f: &str| d.join(f).display().to_string();
    let files: &[(&str, &[u8])] = &[
        ("unknown.csv", b"rigid_ratio,stiffness\n0.0,1\n"),
        ("bad_float.csv", b"rigid_ratio,ea\n0.0,1e7\n0.01,abc\n"),
        ("bad_int.csv", b"elements_per_link\n4.0\n"),
        ("nan.csv", b"ea\nNaN\n"),
        ("empty.csv", b""),
        ("header.csv", b"ea,ei\n"),
        ("short.csv", b"ea,ei\n1e7,13.5\n2e7\n"),
        ("blank.csv", b"ea,ei\n1e7,\n"),
        ("twice.csv", b"ea,ea\n1e7,2e7\n"),
        ("latin1.csv", b"ea\n1e7\n# caf\xe9\n"),
        ("garbage.parquet", b"this is not a Parquet file\n"),
        ("points.txt", b"ea\n1e7\n"),
    ];
    for (name, bytes) in files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    let cases = [
        ("unknown.csv", format!("cases.file {}: column 2 `stiffness`: unknown parameter", p("unknown.csv"))),
        ("bad_float.csv", format!("cases.file {}: line 3, column `ea`: must be a finite number, the parameter is a float (got \"abc\")", p("bad_float.csv"))),
        ("bad_int.csv", "line 2, column `elements_per_link`: must be a whole number such as 4, the parameter is an integer (got \"4.0\")".into()),
        ("nan.csv", "line 2, column `ea`: must be a finite number".into()),
        ("empty.csv", format!("cases.file {}: is empty: the first row must name the parameters", p("empty.csv"))),
        ("header.csv", "has no rows: give one case per row below the header".into()),
        ("short.csv", "line 3: 1 value but the header has 2 columns".into()),
        ("blank.csv", "line 2, column `ei`: empty cell".into()),
        ("twice.csv", "column 2 `ea`: appears twice".into()),
        ("latin1.csv", "not UTF-8 text (invalid byte at offset 12); a CSV cases file must be UTF-8".into()),
        ("garbage.parquet", format!("cases.file {}: not a Parquet file", p("garbage.parquet"))),
        ("points.txt", "must end in .csv or .parquet".into()),
        ("missing.csv", format!("cases.file {}: cannot read: ", p("missing.csv"))),
    ];
    for (file, needle) in cases {
        let e = refused_in(&format!("[cases]\nfile = \"{file}\"\n"), &d);
        assert!(e.contains(&needle), "{needle}\n{e}");
    }
    // a Parquet column of the wrong type, and a null
    let wrong = d.join("wrong.parquet");
    {
        use arrow_array::{ArrayRef, Float64Array, RecordBatch};
        let cols: Vec<(&str, ArrayRef)> = vec![
            ("elements_per_link", Arc::new(Float64Array::from(vec![4.0]))),
            ("ea", Arc::new(Float64Array::from(vec![None]))),
        ];
        let batch = RecordBatch::try_from_iter(cols).unwrap();
        let f = std::fs::File::create(&wrong).unwrap();
        let mut w = parquet::arrow::ArrowWriter::try_new(f, batch.schema(), None).unwrap();
        w.write(&batch).unwrap();
        w.close().unwrap();
    }
    let e = refused_in("[cases]\nfile = \"wrong.parquet\"\n", &d);
    assert!(e.contains("row 1, column `elements_per_link`: a Float64 column, and the parameter is an integer (write it as an integer column)"), "{e}");
    assert!(e.contains("row 1, column `ea`: null"), "{e}");
    // a bad value of a valid type fails as a case, named by its parameters
    write(&d, "bad_value.csv", "ea\n-1.0\n");
    let e = refused_in("[cases]\nfile = \"bad_value.csv\"\n", &d);
    assert!(e.contains("link[1].ea: must be"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

/// `sweep check` counts the cases of each kind of design, and the shipped
/// example grid has its 8 Latin-hypercube cases.
#[test]
fn check_prints_the_case_count_of_designs() {
    let d = tmpdir("check");
    write(
        &d,
        "points.csv",
        "rigid_ratio,elements_per_link\n0.0,2\n0.01,3\n",
    );
    let body = format!(
        "{}{}[cases]\nfile = \"points.csv\"\n",
        axis("ea", "{ logspace = [1e7, 4e7, 3] }"),
        sampling("sobol", 4, 2, &range("alpha", 0.0, 0.2, ""))
    );
    let g = write(&d, "designs.toml", &grid(&body));
    let (code, out, _) = crate::cli::child(&["check", g.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(code, 0, "{out}");
    assert!(out.contains("valid grid \"designs\"; 14 cases"), "{out}");
    assert!(out.contains("  ea                 3 values [N]"), "{out}");
    assert!(out.contains("  alpha              4 values [1/s]"), "{out}");
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("sweeps/design-example1.toml");
    let (code, out, _) = crate::cli::child(&["check", example.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(code, 0, "{out}");
    assert!(
        out.contains("valid grid \"design-example1\"; 8 cases"),
        "{out}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

/// A sampled grid's rows are rerun from the folder alone (the design is
/// drawn again from the stored grid text), and so are a cases-file grid's:
/// the folder keeps the file as `inputs/cases.csv`, so the rerun works with
/// the original file gone.
#[test]
fn rerun_draws_the_design_again_and_reads_the_kept_cases_file() {
    let d = tmpdir("rerun");
    let csv = "rigid_ratio,elements_per_link\n0.0,2\n0.01,3\n";
    write(&d, "points.csv", csv);
    let sampled = sampling(
        "latin_hypercube",
        3,
        5,
        &range("rigid_ratio", 0.0, 0.05, ""),
    );
    for (name, body) in [
        ("sampled", sampled),
        ("file", "[cases]\nfile = \"points.csv\"\n".into()),
    ] {
        let g = write(
            &d,
            &format!("{name}.toml"),
            &grid(&body).replace("0.01\n", "0.001\n"),
        );
        let out = d.join(name);
        let code = crate::common::sweep(&[
            "run",
            g.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ]);
        assert_eq!(code.unwrap(), 0);
        let plan = Plan::from_file(&g).unwrap();
        let id = plan.cases[1].id.clone();
        if name == "file" {
            assert_eq!(
                std::fs::read_to_string(out.join("inputs/cases.csv")).unwrap(),
                csv
            );
            std::fs::remove_file(d.join("points.csv")).unwrap();
        }
        let rr = flexlink_sweep::rerun::rerun(&out, &id).unwrap();
        assert!(rr.differences.is_empty(), "{name}: {:?}", rr.differences);
        assert!(rr.compared > 10, "{name}: {}", rr.compared);
    }
    std::fs::remove_dir_all(&d).unwrap();
}
