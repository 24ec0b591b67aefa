//! Every invalid scenario is refused before any computation, with a message
//! naming the file, the field and the rule; the CLI writes no output for it.

use crate::common::cantilever_toml;
use clap::Parser;
use flexlink_sweep::cli::{run, Cli};
use std::path::Path;

fn valid() -> String {
    cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3)
}

/// Writes `text` to a fresh file, runs `sweep simulate` on it and checks that
/// it is refused with exit code 2, that the message holds every `needle`, and
/// that no output file appears.
fn refused(name: &str, text: &str, needles: &[&str]) {
    refusal(name, text, needles);
}

/// As [`refused`]; returns the message.
fn refusal(name: &str, text: &str, needles: &[&str]) -> String {
    let dir = std::env::temp_dir().join(format!("flexlink-bad-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out.parquet");
    let cli = Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap();
    let err = run(cli).expect_err("must be refused");
    let msg = err.to_string();
    assert_eq!(err.exit_code(), 2, "{msg}");
    assert!(
        msg.contains(file.to_str().unwrap()),
        "message lacks the file: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "message lacks {n:?}: {msg}");
    }
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "files left behind: {left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
    msg
}

fn replace(from: &str, to: &str) -> String {
    let v = valid();
    assert!(v.contains(from), "{from}");
    v.replacen(from, to, 1)
}

#[test]
fn unknown_field() {
    refused(
        "unknown",
        &replace("ei = 13.5", "ei = 13.5\nyoung = 2e11"),
        &["unknown field", "young"],
    );
}

#[test]
fn missing_field() {
    refused(
        "missing",
        &replace("ei = 13.5\n", ""),
        &["missing field", "ei"],
    );
}

#[test]
fn wrong_type() {
    refused(
        "type",
        &replace("elements = 4", "elements = \"four\""),
        &["elements", "invalid type"],
    );
}

#[test]
fn syntax_error() {
    refused("syntax", &replace("ei = 13.5", "ei = = 13.5"), &["ei"]);
}

#[test]
fn non_positive_values() {
    for (from, to, field) in [
        ("length = 0.8", "length = 0.0", "link[1].length"),
        ("ea = 1.8e7", "ea = -1.0", "link[1].ea"),
        ("ei = 13.5", "ei = 0.0", "link[1].ei"),
        (
            "mass_per_length = 0.72",
            "mass_per_length = -0.72",
            "link[1].mass_per_length",
        ),
    ] {
        refused(
            &field.replace(['[', ']', '.'], "_"),
            &replace(from, to),
            &[field, "must be > 0"],
        );
    }
}

#[test]
fn zero_elements() {
    refused(
        "elements",
        &replace("elements = 4", "elements = 0"),
        &["link[1].elements", "at least 1"],
    );
}

#[test]
fn negative_elements_is_a_type_error() {
    refused(
        "negelements",
        &replace("elements = 4", "elements = -2"),
        &["elements"],
    );
}

#[test]
fn negative_damping() {
    refused(
        "alpha",
        &replace("alpha = 1e-1", "alpha = -0.1"),
        &["link[1].alpha", "must be ≥ 0"],
    );
    refused(
        "beta",
        &replace("beta = 1.6e-4", "beta = -1e-4"),
        &["link[1].beta", "must be ≥ 0"],
    );
}

#[test]
fn rigid_zones_leaving_no_flexible_part() {
    let t = replace("rigid_left = 5e-2", "rigid_left = 0.2");
    refused("rigidleft", &t, &["link[1].rigid_left", "flexible part"]);
    let t = replace("rigid_right = 5e-2", "rigid_right = 0.25");
    refused("rigidright", &t, &["link[1].rigid_right", "flexible part"]);
    let t = replace("elements = 4", "elements = 1")
        .replace("rigid_left = 5e-2", "rigid_left = 0.4")
        .replace("rigid_right = 5e-2", "rigid_right = 0.4");
    refused("rigidboth", &t, &["link[1].rigid_left", "flexible part"]);
}

#[test]
fn bad_time_steps() {
    refused(
        "dtzero",
        &replace("time_step = 1e-6", "time_step = 0.0"),
        &["simulation.time_step", "must be > 0"],
    );
    refused(
        "dtneg",
        &replace("time_step = 1e-6", "time_step = -1e-6"),
        &["simulation.time_step", "must be > 0"],
    );
    refused(
        "dtbig",
        &replace("time_step = 1e-6", "time_step = 1.0"),
        &["simulation.time_step", "must not exceed"],
    );
}

#[test]
fn nan_and_infinity() {
    refused(
        "nan",
        &replace("ei = 13.5", "ei = nan"),
        &["link[1].ei", "finite"],
    );
    refused(
        "inf",
        &replace("end_time = 1e-3", "end_time = inf"),
        &["simulation.end_time", "finite"],
    );
    refused(
        "loadnan",
        &replace("fy = 1.0", "fy = nan"),
        &["load[1].fy", "finite"],
    );
}

#[test]
fn bad_load_references() {
    refused(
        "loadlink",
        &replace("link = 1", "link = 2"),
        &["load[1].link", "existing link"],
    );
    refused(
        "loadnode",
        &replace("at = \"tip\"", "at = 9"),
        &["load[1].at", "node index"],
    );
    refused(
        "ramp",
        &replace(
            "{ kind = \"step\", t0 = 0.0 }",
            "{ kind = \"ramp\", t0 = 1.0, t1 = 0.5 }",
        ),
        &["load[1].profile.t1"],
    );
    refused(
        "table",
        &replace(
            "{ kind = \"step\", t0 = 0.0 }",
            "{ kind = \"table\", t = [0.0, 0.0], value = [1.0] }",
        ),
        &[
            "load[1].profile.value",
            "load[1].profile.t",
            "strictly increasing",
        ],
    );
}

#[test]
fn clamped_base_cannot_spin() {
    refused(
        "spin",
        &format!("{}\n[initial]\nangular_velocity = 1.0\n", valid()),
        &["initial.angular_velocity", "clamped"],
    );
}

#[test]
fn unreadable_file() {
    let dir = std::env::temp_dir().join(format!("flexlink-missing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("does-not-exist.toml");
    let out = dir.join("out.parquet");
    let cli = Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
    .unwrap();
    let err = run(cli).unwrap_err();
    assert_eq!(err.exit_code(), 2);
    let msg = err.to_string();
    assert!(
        msg.contains("does-not-exist.toml") && msg.contains("cannot read"),
        "{msg}"
    );
    assert!(!out.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_output_that_cannot_be_written_fails_cleanly() {
    let dir = std::env::temp_dir().join(format!("flexlink-nowrite-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("case.toml");
    std::fs::write(&file, valid()).unwrap();
    // the output's parent is a regular file: the directory cannot be created
    let out = file.join("h.parquet");
    let err = run(Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap())
    .unwrap_err();
    assert_eq!(err.exit_code(), 1);
    assert!(err.to_string().contains("h.parquet"), "{err}");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sizes_that_would_exhaust_memory_or_time() {
    refused(
        "manyelements",
        &replace("elements = 4", "elements = 4000000000"),
        &["link[1].elements", "at most"],
    );
    refused(
        "manysteps",
        &replace("time_step = 1e-6", "time_step = 1e-20"),
        &["simulation.time_step", "steps"],
    );
    refused(
        "manysamples",
        &replace("time_step = 1e-6", "time_step = 1e-12")
            .replace("sample_interval = 5e-6", "sample_interval = 1e-12"),
        &["simulation.sample_interval", "samples"],
    );
}

fn two_links(extra: &str) -> String {
    let link =
        "\n[[link]]\nlength = 0.4\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nelements = 2\n";
    format!("[simulation]\nend_time = 1e-3\ntime_step = 1e-6\n[base]\nsupport = \"pinned\"\n{link}{link}{link}{extra}")
}

#[test]
fn bad_joints_are_refused() {
    refused(
        "jointlink",
        &two_links("[[joint]]\nbetween = [1, 4]\n"),
        &["joint[1].between", "existing links"],
    );
    refused(
        "jointloop",
        &two_links("[[joint]]\nbetween = [1, 2]\n[[joint]]\nbetween = [3, 1]\n"),
        &["joint[2].between", "link k to link k + 1"],
    );
    refused(
        "jointgap",
        &two_links("[[joint]]\nbetween = [1, 2]\n"),
        &["joint", "links 2 and 3 are not joined", "not connected"],
    );
    refused("jointtwice", &two_links("[[joint]]\nbetween = [1, 2]\n[[joint]]\nbetween = [1, 2]\n[[joint]]\nbetween = [2, 3]\n"), &["links 1 and 2 are joined more than once"]);
    refused(
        "jointflex",
        &two_links(
            "[[joint]]\nbetween = [1, 2]\nkind = \"flexible\"\n[[joint]]\nbetween = [2, 3]\n",
        ),
        &["joint[1].radial_stiffness", "must be > 0"],
    );
}

#[test]
fn bad_actuators_are_refused() {
    let act = |joint: u32, profile: &str| {
        format!("[[actuator]]\njoint = {joint}\ntorque = 1.0\nprofile = {profile}\n")
    };
    refused(
        "acttwo",
        &two_links(&(act(1, "{ kind = \"constant\" }") + &act(1, "{ kind = \"constant\" }"))),
        &["actuator[2].joint", "already drives"],
    );
    refused(
        "actjoint",
        &two_links(&act(3, "{ kind = \"constant\" }")),
        &["actuator[1].joint", "must be 0"],
    );
    refused(
        "acttable",
        &two_links(&act(
            0,
            "{ kind = \"table\", t = [0.0, 0.2, 0.1], value = [0.0, 1.0, 0.0] }",
        )),
        &["actuator[1].profile.t", "strictly increasing"],
    );
    refused(
        "actpulse",
        &two_links(&act(
            0,
            "{ kind = \"pulse\", t0 = 0.5, t1 = 0.5, t2 = 1.0 }",
        )),
        &["actuator[1].profile.t1", "greater than t0"],
    );
    refused(
        "actnan",
        &two_links("[[actuator]]\njoint = 0\ntorque = nan\n"),
        &["actuator[1].torque", "finite"],
    );
}

#[test]
fn bad_motions_are_refused() {
    let m =
        |motion: &str| format!("[[actuator]]\njoint = 1\nkind = \"motion\"\nmotion = {motion}\n");
    refused(
        "rise0",
        &two_links(&m("{ kind = \"parabolic\", angle = 0.5, rise_time = 0.0 }")),
        &["actuator[1].motion.rise_time", "must be > 0"],
    );
    refused(
        "riseneg",
        &two_links(&m("{ kind = \"quintic\", angle = 0.5, rise_time = -1.0 }")),
        &["actuator[1].motion.rise_time", "must be > 0"],
    );
    refused(
        "nomotion",
        &two_links("[[actuator]]\njoint = 1\nkind = \"motion\"\n"),
        &["actuator[1].motion", "is required"],
    );
    refused(
        "torquemotion",
        &two_links("[[actuator]]\njoint = 1\ntorque = 1.0\nmotion = { kind = \"cubic\", angle = 0.5, rise_time = 1.0 }\n"),
        &["actuator[1].motion", "belongs to"],
    );
    refused(
        "motiontable",
        &two_links(&m(
            "{ kind = \"table\", t = [0.0, 1.0, 1.0], value = [0.0, 0.5, 0.6] }",
        )),
        &["actuator[1].motion.t", "strictly increasing"],
    );
    refused(
        "motionstart",
        &two_links(&m(
            "{ kind = \"table\", t = [0.0, 1.0], value = [0.2, 0.5] }",
        )),
        &["actuator[1].motion.value", "start at 0"],
    );
}

#[test]
fn actuators_that_cannot_act_are_refused() {
    // a motion table without values: refused, not a panic
    let t = two_links("[[actuator]]\njoint = 1\nkind = \"motion\"\nmotion = { kind = \"table\", t = [0.5], value = [] }\n");
    refused(
        "motionempty",
        &t,
        &["actuator[1].motion.value", "as many entries"],
    );
    // a motion at the base with an initial spin
    let t = two_links("[initial]\nangular_velocity = 1.0\n[[actuator]]\njoint = 0\nkind = \"motion\"\nmotion = { kind = \"cubic\", angle = 0.5, rise_time = 1.0 }\n");
    refused(
        "motionspin",
        &t,
        &[
            "initial.angular_velocity",
            "φ̇(0) = 0e0 rad/s",
            "got 1e0 rad/s",
        ],
    );
    // only the base may start moving: a joint's motion starts at rest
    let t = two_links("[[actuator]]\njoint = 1\nkind = \"motion\"\nmotion = { kind = \"constant_speed\", rate = 1.0 }\n");
    refused(
        "jointspeed",
        &t,
        &["actuator[1].motion", "a joint's motion must start at rest"],
    );
    // any actuator on a clamped base
    let t = two_links("[[actuator]]\njoint = 0\ntorque = 1.0\n")
        .replace("support = \"pinned\"", "support = \"clamped\"");
    refused(
        "clampedtorque",
        &t,
        &["actuator[1].joint", "clamped base cannot be actuated"],
    );
}

#[test]
fn unknown_mass_solver() {
    refused(
        "mass_solver",
        &replace("[simulation]", "[simulation]\nmass_solver = \"cholesky\""),
        &["mass_solver", "cholesky", "block_tridiagonal"],
    );
}

#[test]
fn unknown_formulation() {
    refused(
        "formulation",
        &format!("formulation = \"lumped\"\n{}", valid()),
        &["formulation", "lumped", "proposed", "conventional"],
    );
}

#[test]
fn conventional_rigid_zones_must_leave_a_flexible_part() {
    // 0.4 + 0.4 m of rigid zones on a 0.8 m link (the proposed formulation
    // refuses it already per element; the conventional one per link)
    let text = format!(
        "formulation = \"conventional\"\n{}",
        cantilever_toml(0.4, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3)
    );
    refused(
        "conventional-rigid",
        &text,
        &["link[1].rigid_right", "rigid_left + rigid_right < length"],
    );
}

#[test]
fn conventional_node_loads_on_links_with_rigid_zones() {
    let text = format!(
        "formulation = \"conventional\"\n{}",
        cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3).replace("at = \"tip\"", "at = 2")
    );
    refused(
        "conventional-node-load",
        &text,
        &[
            "load[1].at",
            "different points in the two formulations",
            "\"tip\"",
        ],
    );
}

#[test]
fn integrator_fields_out_of_range_are_refused() {
    let with = |lines: &str| valid().replace("[simulation]", &format!("[simulation]\n{lines}"));
    refused(
        "integrator_fields",
        &with("integrator = \"generalized_alpha\"\nspectral_radius = 1.5\nnewton_tolerance = 0.0\nmax_iterations = 0"),
        &[
            "simulation.spectral_radius: must be a number from 0 to 1",
            "simulation.newton_tolerance: must be > 0 and at most 1e-2",
            "simulation.max_iterations: must be from 1 to 100",
        ],
    );
    refused(
        "integrator_name",
        &with("integrator = \"euler\""),
        &["integrator", "euler"],
    );
}

/// Every enum-like field, given a bad value, names the field and lists its
/// valid values, in the words of the scenario file (not serde's "variant"
/// of an internal "untagged" type).
#[test]
fn bad_enum_values_name_the_field_and_list_the_valid_values() {
    let pinned = valid().replace("support = \"clamped\"", "support = \"pinned\"");
    let actuator = |body: &str| format!("{pinned}\n[[actuator]]\njoint = 0\n{body}\n");
    let cases: Vec<(&str, String, &str, &[&str])> = vec![
        (
            "formulation",
            format!("formulation = \"lumped\"\n{}", valid()),
            "formulation",
            &["proposed", "conventional"],
        ),
        (
            "integrator",
            replace("[simulation]", "[simulation]\nintegrator = \"euler\""),
            "simulation.integrator",
            &["rk4", "generalized_alpha"],
        ),
        (
            "mass_solver",
            replace("[simulation]", "[simulation]\nmass_solver = \"lu\""),
            "simulation.mass_solver",
            &["auto", "block_tridiagonal", "banded", "dense"],
        ),
        (
            "support",
            replace("support = \"clamped\"", "support = \"fixed\""),
            "base.support",
            &["clamped", "pinned"],
        ),
        (
            "at",
            replace("at = \"tip\"", "at = \"middle\""),
            "load.at",
            &["tip", "first", "node index"],
        ),
        (
            "at_negative",
            replace("at = \"tip\"", "at = -1"),
            "load.at",
            &["tip", "first", "node index"],
        ),
        (
            "frame",
            replace("at = \"tip\"", "at = \"tip\"\nframe = \"body\""),
            "load.frame",
            &["global", "link"],
        ),
        (
            "profile",
            replace("kind = \"step\"", "kind = \"square\""),
            "profile.kind",
            &["constant", "step", "ramp", "pulse", "sine", "table"],
        ),
        (
            "joint",
            two_links(
                "[[joint]]\nbetween = [1, 2]\nkind = \"rigid\"\n[[joint]]\nbetween = [2, 3]\n",
            ),
            "joint.kind",
            &["perfect", "flexible"],
        ),
        (
            "actuator",
            actuator("kind = \"servo\""),
            "actuator.kind",
            &["torque", "motion", "pd"],
        ),
        (
            "motion",
            actuator(
                "kind = \"motion\"\nmotion = { kind = \"linear\", angle = 1.0, rise_time = 0.1 }",
            ),
            "actuator.motion.kind",
            &[
                "parabolic",
                "cubic",
                "quintic",
                "table",
                "spline",
                "spin_up",
                "constant_speed",
            ],
        ),
    ];
    for (name, text, field, values) in cases {
        let msg = refusal(&format!("named-{name}"), &text, &[field]);
        for v in values {
            assert!(msg.contains(v), "{name}: message lacks {v:?}: {msg}");
        }
        for word in ["untagged", "variant", "LoadPoint", "enum"] {
            assert!(!msg.contains(word), "{name}: message says {word:?}: {msg}");
        }
    }
    // a field that does not belong to the profile's kind is named
    refused(
        "profile-field",
        &replace(
            "kind = \"step\", t0 = 0.0",
            "kind = \"step\", t0 = 0.0, t1 = 1.0",
        ),
        &["profile", "`t1`", "\"step\"", "t0"],
    );
    refused(
        "profile-missing",
        &replace("kind = \"step\", t0 = 0.0", "kind = \"ramp\", t0 = 0.0"),
        &["profile", "requires `t1`"],
    );
}

/// Finite but degenerate values (which used to pass validation and run
/// into "unstable at t = 0") are refused naming the field and its range.
#[test]
fn degenerate_values_are_refused_with_their_range() {
    for (from, to, field, range) in [
        (
            "length = 0.8",
            "length = 1e300",
            "link[1].length",
            "from 1e-6 to 1e4 m",
        ),
        (
            "length = 0.8",
            "length = 1e-7",
            "link[1].length",
            "from 1e-6 to 1e4 m",
        ),
        (
            "ea = 1.8e7",
            "ea = 1e308",
            "link[1].ea",
            "from 1e-9 to 1e15 N",
        ),
        (
            "ei = 13.5",
            "ei = 1e308",
            "link[1].ei",
            "from 1e-9 to 1e15 N·m²",
        ),
        (
            "mass_per_length = 0.72",
            "mass_per_length = 1e-300",
            "link[1].mass_per_length",
            "from 1e-9 to 1e9 kg/m",
        ),
        (
            "alpha = 1e-1",
            "alpha = 1e300",
            "link[1].alpha",
            "from 0 to 1e9 1/s",
        ),
        (
            "beta = 1.6e-4",
            "beta = 1e300",
            "link[1].beta",
            "from 0 to 1e3 s",
        ),
        (
            "fy = 1.0",
            "fy = 1e300",
            "load[1].fy",
            "from -1e12 to 1e12 N",
        ),
        (
            "end_time = 1e-3",
            "end_time = 1e300",
            "simulation.end_time",
            "to 1e6 s",
        ),
    ] {
        refused(
            &format!("degenerate-{}", field.replace(['[', ']', '.'], "_")),
            &replace(from, to),
            &[field, range],
        );
    }
}

/// Files over 4 MiB are refused at once (only 4 MiB + 1 byte is read),
/// naming the file and the rule; a long invalid line gives a short message;
/// non-UTF-8 text is refused as such.
#[test]
fn oversized_and_binary_input_is_refused_quickly() {
    let dir = crate::common::tmpdir("input", "big");
    let big = dir.join("big.toml");
    let mut text = valid();
    text.push_str(&format!("# {}\n", "x".repeat(5 << 20)));
    std::fs::write(&big, &text).unwrap();
    let path = big.to_str().unwrap();
    let out = dir.join("o.parquet");
    let check = ["check", path];
    let simulate = ["simulate", path, "--out", out.to_str().unwrap(), "-q"];
    for args in [&check[..], &simulate[..]] {
        let cmd = args[0];
        let start = std::time::Instant::now();
        let e = crate::common::sweep(args).expect_err("too large");
        let msg = e.to_string();
        assert!(
            start.elapsed().as_secs_f64() < 1.0,
            "{cmd}: {:?}",
            start.elapsed()
        );
        assert_eq!(e.exit_code(), 2, "{msg}");
        assert!(msg.contains(path) && msg.contains("at most 4 MiB"), "{msg}");
        assert!(msg.len() < 1000, "{}", msg.len());
    }
    // one invalid line of 1 MB: the parser's excerpt of it is cut
    let long = dir.join("long.toml");
    std::fs::write(
        &long,
        format!("{}\ntitle = \"{}\" junk\n", valid(), "y".repeat(1 << 20)),
    )
    .unwrap();
    let e = crate::common::sweep(&["check", long.to_str().unwrap()]).expect_err("invalid");
    let msg = e.to_string();
    assert_eq!(e.exit_code(), 2, "{msg}");
    assert!(msg.len() < 4000, "a message of {} bytes", msg.len());
    assert!(msg.contains("long.toml") && msg.contains('…'), "{msg}");
    // not UTF-8
    let bin = dir.join("bin.toml");
    let mut bytes = valid().into_bytes();
    bytes.extend_from_slice(b"title = \"\xff\xfe\"\n");
    std::fs::write(&bin, bytes).unwrap();
    let e = crate::common::sweep(&["check", bin.to_str().unwrap()]).expect_err("binary");
    assert_eq!(e.exit_code(), 2);
    assert!(
        e.to_string().contains("bin.toml") && e.to_string().contains("UTF-8"),
        "{e}"
    );
    // an endless input
    if Path::new("/dev/zero").exists() {
        let start = std::time::Instant::now();
        let e = crate::common::sweep(&["check", "/dev/zero"]).expect_err("endless");
        assert!(e.to_string().contains("at most 4 MiB"), "{e}");
        assert!(start.elapsed().as_secs_f64() < 1.0);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The dense solvers (mass_solver = "dense", the implicit integrator's
/// iteration matrix) hold n × n matrices: they are refused above
/// MAX_DENSE_MATRIX_COORDINATES, naming the field that chose them.
#[test]
fn dense_solvers_are_refused_for_models_too_large_for_them() {
    use flexlink_solver::model::MAX_DENSE_MATRIX_COORDINATES;
    let k = MAX_DENSE_MATRIX_COORDINATES / 3 + 1; // 3 coordinates per element
    let with = |k: usize| cantilever_toml(0.0, k as u32, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-3);
    let big = with(k);
    refused(
        "dense-big",
        &big.replacen("[simulation]", "[simulation]\nmass_solver = \"dense\"", 1),
        &[
            "simulation.mass_solver",
            "dense",
            &MAX_DENSE_MATRIX_COORDINATES.to_string(),
        ],
    );
    refused(
        "implicit-big",
        &big.replacen(
            "[simulation]",
            "[simulation]\nintegrator = \"generalized_alpha\"",
            1,
        ),
        &[
            "simulation.integrator",
            "dense",
            &MAX_DENSE_MATRIX_COORDINATES.to_string(),
        ],
    );
    // at the limit, and with the default solver above it, the model builds
    let at = with(k - 1).replacen("[simulation]", "[simulation]\nmass_solver = \"dense\"", 1);
    let sc = flexlink_solver::Scenario::from_toml_str(&at, "at.toml").unwrap();
    assert_eq!(
        flexlink_solver::Model::build(&sc, "at.toml")
            .unwrap()
            .n_red(),
        MAX_DENSE_MATRIX_COORDINATES
    );
    let sc = flexlink_solver::Scenario::from_toml_str(&big, "big.toml").unwrap();
    assert!(flexlink_solver::Model::build(&sc, "big.toml").is_ok());
}

/// The size limits match what the commands can do: more elements than
/// MAX_ELEMENTS (in one link or in all) and histories of more than
/// MAX_HISTORY_VALUES values are refused; the largest model allowed is
/// checked in well under a second (the stability prediction skips it).
#[test]
fn size_limits_refuse_what_would_not_fit_and_pass_the_largest_allowed_model() {
    use flexlink_solver::scenario::{MAX_ELEMENTS, MAX_HISTORY_VALUES};
    let max = MAX_ELEMENTS.to_string();
    refused(
        "elements-one",
        &replace("elements = 4", &format!("elements = {}", MAX_ELEMENTS + 1)),
        &["link[1].elements", "at most", &max],
    );
    let half = MAX_ELEMENTS / 2 + 1;
    refused(
        "elements-all",
        &two_links("").replace("elements = 2", &format!("elements = {half}")),
        &["link", "elements in all", &max],
    );
    // 1e6 samples of about 3·4 100 signals
    refused(
        "history",
        &cantilever_toml(0.0, MAX_ELEMENTS, 1.8e7, 0.1, 1.6e-4, 1e-6, 1.0)
            .replace("sample_interval = 5e-3", "sample_interval = 1e-6"),
        &[
            "simulation.sample_interval",
            &format!("{MAX_HISTORY_VALUES:e}"),
            "values",
        ],
    );
    let d = crate::common::tmpdir("input", "largest");
    let f = crate::common::write(
        &d,
        "largest.toml",
        &cantilever_toml(0.0, MAX_ELEMENTS, 1.8e7, 0.1, 1.6e-4, 1e-9, 1e-8),
    );
    let start = std::time::Instant::now();
    assert_eq!(
        crate::common::sweep(&["check", f.to_str().unwrap()]).unwrap(),
        0
    );
    assert!(start.elapsed().as_secs_f64() < 1.0, "{:?}", start.elapsed());
    std::fs::remove_dir_all(&d).unwrap();
}
