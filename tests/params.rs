//! The declared grid parameters (`flexlink_sweep::grid::params::declarations`,
//! listed by `sweep params`): their ranges and units are the scenario's,
//! and the table lists each once. (That every declaration applies to a
//! valid scenario, and that every shortcut `params::apply` accepts is
//! declared, is tested beside them, in `crates/sweep/src/grid/params.rs`.)

use flexlink_solver::scenario;
use flexlink_sweep::cli::{params_table, ParamsFormat};
use flexlink_sweep::grid::params::{declaration, declarations, Kind, Range};

#[test]
fn ranges_and_units_come_from_the_scenario() {
    let d = declaration("length").unwrap();
    assert_eq!(d.unit, "m");
    assert_eq!(
        d.range,
        Range::Interval {
            lo: scenario::MIN_LENGTH,
            hi: scenario::MAX_LENGTH,
            lo_open: false
        }
    );
    assert_eq!(d.range.describe(), "1e-6 to 1e4");
    let e = declaration("linkK.elements").unwrap();
    assert_eq!(
        e.range,
        Range::Integers(1, scenario::MAX_ELEMENTS_PER_LINK as i64)
    );
    assert_eq!(e.kind, Kind::Integer);
    // indexed names resolve to their K form
    assert_eq!(declaration("load2.fy").unwrap().name, "loadK.fy");
    assert_eq!(declaration("actuator1.motion.rise_time").unwrap().unit, "s");
    assert_eq!(declaration("link3.ea").unwrap().unit, "N");
    assert!(declaration("load.fy").is_none());
    assert!(declaration("nothing").is_none());
    // every enum list of the scenario is some parameter's range
    for (key, values) in scenario::NAMED_FIELDS {
        if *key == "profile.kind" || *key == "load.at" {
            continue;
        }
        assert!(
            declarations()
                .iter()
                .any(|d| d.range == Range::Named(key) && d.range.values() == *values),
            "{key}"
        );
    }
    let s = declaration("support").unwrap();
    assert_eq!(s.range.describe(), "\"clamped\", \"pinned\"");
}

#[test]
fn the_table_lists_every_declaration_once() {
    let decls = declarations();
    let tsv = params_table(ParamsFormat::Tsv);
    let lines: Vec<&str> = tsv.lines().collect();
    assert_eq!(lines[0], "parameter\ttype\tunit\tvalid values\tmeaning");
    assert_eq!(lines.len(), decls.len() + 1);
    for (l, d) in lines[1..].iter().zip(decls) {
        let cells: Vec<&str> = l.split('\t').collect();
        assert_eq!(cells.len(), 5, "{l}");
        assert_eq!(cells[0], d.name);
        assert_eq!(cells[1], d.kind.name());
        assert_eq!(cells[2], d.unit);
        assert!(!cells[3].is_empty() && !cells[4].is_empty(), "{l}");
    }
    let mut names: Vec<&str> = decls.iter().map(|d| d.name).collect();
    names.sort();
    let n = names.len();
    names.dedup();
    assert_eq!(names.len(), n, "a name declared twice");
    // the text table: columns aligned (the type column starts at the same
    // character on every row)
    let text = params_table(ParamsFormat::Text);
    let rows: Vec<&str> = text.lines().take(decls.len() + 2).collect();
    let col = |l: &str, word: &str| l.find(word).map(|b| l[..b].chars().count());
    let at = col(rows[0], "type").unwrap();
    for (r, d) in rows[2..].iter().zip(decls) {
        assert!(r.starts_with(d.name), "{r}");
        assert_eq!(col(r, d.kind.name()), Some(at), "{r}");
    }
}
