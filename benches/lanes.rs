//! Throughput of the batch lanes (`flexlink_solver::batch`): case·steps per
//! second on one core for Table I cantilevers of 4 and 12 elements, each
//! case with its own rigid zones, run alone on the scalar path (one lane),
//! two at a time on 128-bit lanes (SSE2 / NEON) and four at a time on AVX
//! lanes where the processor has them, measured side by side (alternating
//! rounds, median of 7).
//!
//! Run: `cargo bench --bench lanes` (prints a table; no assertions);
//! `-- --lanes N` times only N lanes (for a profiler).

#[path = "common.rs"]
mod common;

use flexlink_solver::batch::simulate_lanes;
use flexlink_solver::lanes::Isa;
use flexlink_solver::{simulate_until, Cancel, Model, Scenario};
use std::time::Instant;

/// Four cases of `n` elements (rigid zones 0 to 3 % of the link), 20 000
/// steps of 1e-7 s each, two samples.
fn cases(n: u32) -> Vec<Model> {
    (0..4)
        .map(|k| {
            let rigid = 0.008 * k as f64 * (4.0 / n as f64).min(1.0);
            let text =
                common::cantilever_scenario(n, rigid, 2e-3, 1e-7, "sample_interval = 1e-3", "");
            let sc = Scenario::from_toml_str(&text, "bench").unwrap();
            Model::build(&sc, "bench").unwrap()
        })
        .collect()
}

/// Seconds to run all four cases once with `lanes` lanes.
fn round(models: &[Model], lanes: usize) -> f64 {
    let refs: Vec<&Model> = models.iter().collect();
    let never = Cancel::never();
    let t = Instant::now();
    match lanes {
        1 => refs.iter().for_each(|m| drop(simulate_until(m, &never))),
        2 => drop(simulate_lanes(Isa::Vec128, &refs, &never)),
        _ => drop(simulate_lanes(Isa::Avx, &refs, &never)),
    }
    t.elapsed().as_secs_f64()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let only: Option<usize> = args
        .iter()
        .position(|a| a == "--lanes")
        .and_then(|i| args.get(i + 1)?.parse().ok());
    if let Some(lanes) = only {
        for n in [4, 12] {
            let models = cases(n);
            let s: f64 = (0..7).map(|_| round(&models, lanes)).sum();
            println!("{n} elements, {lanes} lanes: {s:.3} s");
        }
        return;
    }
    let lanes: Vec<usize> = if Isa::Avx.is_available() {
        vec![1, 2, 4]
    } else {
        vec![1, 2]
    };
    println!("instruction set: {}", Isa::detect().describe());
    println!("| elements | lanes | case·steps/s | µs per case·step | vs 1 lane |");
    println!("|---|---|---|---|---|");
    for n in [4, 12] {
        let models = cases(n);
        let steps: u64 = models.iter().map(|m| m.settings.n_steps).sum();
        let mut t = vec![Vec::new(); lanes.len()];
        for _ in 0..7 {
            for (i, &w) in lanes.iter().enumerate() {
                t[i].push(round(&models, w));
            }
        }
        let med = |v: &mut Vec<f64>| {
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let base = med(&mut t[0].clone());
        for (i, &w) in lanes.iter().enumerate() {
            let s = med(&mut t[i]);
            println!(
                "| {n} | {w} | {:.3e} | {:.3} | {:.2}× |",
                steps as f64 / s,
                s / steps as f64 * 1e6,
                base / s
            );
        }
    }
}
