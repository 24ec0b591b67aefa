//! `sweep simulate` end to end: the history Parquet file has the documented
//! columns, units and metadata, and its values match the in-memory run.

use crate::common::cantilever_toml;
use arrow_array::{cast::AsArray, types::Float64Type};
use clap::Parser;
use flexlink_sweep::cli::{run, Cli};
use flexlink_sweep::output::history::history_schema;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

fn tmpdir(name: &str) -> std::path::PathBuf {
    crate::common::tmpdir("cli", name)
}

#[test]
fn simulate_writes_the_documented_history() {
    let dir = tmpdir("hist");
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-3);
    let file = dir.join("case.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("h.parquet");
    let code = run(Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap())
    .unwrap();
    assert_eq!(code, 0);
    let f = std::fs::File::open(&out).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(f).unwrap();
    let kv: std::collections::HashMap<String, String> = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .map(|k| (k.key.clone(), k.value.clone().unwrap_or_default()))
        .collect();
    assert_eq!(kv["flexlink.scenario"], text);
    assert_eq!(kv["flexlink.outcome"], "completed");
    assert_eq!(kv["flexlink.steps"], "2000");
    assert!(kv["flexlink.created"].ends_with('Z'));
    let schema = builder.schema().clone();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    let mut expected = vec!["t".to_string()];
    for i in 0..5 {
        for c in ["x", "y", "theta"] {
            expected.push(format!("node{i}_{c}"));
        }
    }
    for c in ["x", "y", "theta", "deflection"] {
        expected.push(format!("link1_tip_{c}"));
    }
    expected.push("joint0_angle".into());
    for e in [
        "kinetic_energy",
        "strain_energy",
        "external_work",
        "dissipated_energy",
        "neglected_inertia_work",
        "numerical_dissipation",
    ] {
        expected.push(e.into());
    }
    assert_eq!(names, expected);
    let unit = |n: &str| schema.field_with_name(n).unwrap().metadata()["unit"].clone();
    assert_eq!(
        (
            unit("t"),
            unit("node3_theta"),
            unit("link1_tip_y"),
            unit("strain_energy")
        ),
        ("s".into(), "rad".into(), "m".into(), "J".into())
    );
    // the schema on disk is the one declared once
    let m = crate::common::model(&text);
    let declared = history_schema(&flexlink_solver::observe::signals(&m));
    assert_eq!(declared.fields().len(), schema.fields().len());
    let batches: Vec<_> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let rows: usize = batches.iter().map(|b| b.num_rows()).sum();
    assert_eq!(rows, 201); // t = 0 and every 1e-5 s
    let (_, hist) = flexlink_solver::simulate(&m);
    let tip = batches[0]
        .column_by_name("link1_tip_y")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert_eq!(
        tip.value(200),
        *hist.column("link1_tip_y").unwrap().last().unwrap()
    );
    // the clamped node never moves
    let x0 = batches[0]
        .column_by_name("node0_x")
        .unwrap()
        .as_primitive::<Float64Type>();
    assert!(x0.values().iter().all(|&v| v == 0.0));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_unstable_run_is_an_outcome_with_its_history_written() {
    let dir = tmpdir("unstable");
    // a step far above the RK4 limit of the axial modes
    let text = cantilever_toml(0.05, 4, 1.8e9, 0.1, 1.6e-4, 1e-6, 1e-3);
    let file = dir.join("case.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("h.parquet");
    let code = run(Cli::try_parse_from([
        "sweep",
        "simulate",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
    ])
    .unwrap())
    .unwrap();
    assert_eq!(code, 3);
    let builder =
        ParquetRecordBatchReaderBuilder::try_new(std::fs::File::open(&out).unwrap()).unwrap();
    let outcome = builder
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .unwrap()
        .iter()
        .find(|k| k.key == "flexlink.outcome")
        .and_then(|k| k.value.clone())
        .unwrap();
    assert!(outcome.starts_with("unstable at t = "), "{outcome}");
    std::fs::remove_dir_all(&dir).unwrap();
}
