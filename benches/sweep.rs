//! End to end grid timings (no assertions): the Table III grid
//! (`sweeps/table3.toml`, or its 4- and 6-element columns with `--quick`)
//! and a grid of many short cases on 1 and 2 threads (the speed-up).
//!
//! Run: `cargo bench --bench sweep` (full Table III: about a minute),
//! `cargo bench --bench sweep -- --quick` (its 4- and 6-element columns) or
//! `cargo bench --bench sweep -- --many` (only the many short cases).

#[path = "common.rs"]
mod common;

use flexlink_sweep::exec::{run_grid, RunOptions, Shard};
use flexlink_sweep::grid::Plan;
use std::path::Path;
use std::time::Instant;

fn run(plan: &Plan, threads: usize, name: &str) -> f64 {
    let out = std::env::temp_dir().join(format!(
        "flexlink-bench-{}-{name}-{threads}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&out);
    let opts = RunOptions {
        out: out.clone(),
        threads: Some(threads),
        shard: Shard { index: 1, count: 1 },
        resume: false,
        quiet: true,
        cancel: flexlink_solver::Cancel::never(),
        progress_interval: std::time::Duration::from_secs(10),
        lanes: 4,
    };
    let t = Instant::now();
    let s = run_grid(plan, &opts).expect("grid runs");
    let wall = t.elapsed().as_secs_f64();
    assert_eq!(s.failed, 0);
    let _ = std::fs::remove_dir_all(&out);
    wall
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    let many_only = std::env::args().any(|a| a == "--many");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut text = std::fs::read_to_string(root.join("sweeps/table3.toml")).unwrap();
    if quick {
        text = text.replace("values = [4, 6, 8, 12]", "values = [4, 6]");
    }
    let plan = Plan::from_str(&text, "sweeps/table3.toml", &root.join("sweeps")).unwrap();
    if !many_only {
        let w = run(&plan, 2, "table3");
        println!(
            "table3 grid ({} cells{}): {w:.1} s wall on 2 threads",
            plan.cases.len(),
            if quick { ", 4 and 6 elements" } else { "" }
        );
    }

    // many short cases: 300 cantilevers of 2000 steps each
    let many = format!(
        r#"
[grid]
name = "many"
{}
[[axis]]
parameter = "rigid_ratio"
values = [0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03, 0.035, 0.04, 0.045]
[[axis]]
parameter = "load1.fy"
values = [0.05, 0.15, 0.25, 0.35, 0.45, 0.55, 0.65, 0.75, 0.85, 0.95, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 1.8, 1.9, 2.0]
"#,
        common::cantilever_scenario(4, 0.0, 2e-3, 1e-6, "", "scenario.")
    );
    let plan = Plan::from_str(&many, "many.toml", Path::new(".")).unwrap();
    // alternate 1 and 2 threads (the machine's speed drifts), medians of 7
    let (mut w1, mut w2) = (Vec::new(), Vec::new());
    for _ in 0..7 {
        w1.push(run(&plan, 1, "many"));
        w2.push(run(&plan, 2, "many"));
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    let (t1, t2) = (median(&mut w1), median(&mut w2));
    let n = plan.cases.len() as f64;
    println!(
        "{} short cases: {:.0} cases/s on 1 thread, {:.0} cases/s on 2 threads, speed-up {:.2}",
        plan.cases.len(),
        n / t1,
        n / t2,
        t1 / t2
    );
}
