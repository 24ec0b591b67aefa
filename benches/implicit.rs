//! Time to the answer with generalized-α: the in-process solve (no process
//! start, no file, no sampling) of the paper's three examples as shipped
//! (EA = 1.8e9 N), with the integrator switched to generalized-α (ρ∞ = 0.9)
//! at the steps the accuracy targets are stated for; beside it RK4's time
//! per step at the shipped step, measured over a short run, and the RK4
//! time to the same end that it implies. Prints Newton iterations per step
//! and the factorizations.
//!
//!   cargo bench --bench implicit
//!   cargo bench --bench implicit -- --peer   # the peer cantilever only (benches/peer-alpha.sh)
mod common;

use flexlink_solver::scenario::IntegratorChoice;
use flexlink_solver::simulate::run_model;
use flexlink_solver::{Model, Outcome, Scenario};
use std::time::Instant;

/// Median of 5 wall times (s) of the whole run of `model`, and its counts.
fn solve(model: &Model) -> (f64, flexlink_solver::integrate::Stats) {
    let mut walls = Vec::new();
    let mut stats = Default::default();
    for _ in 0..5 {
        let t = Instant::now();
        let (out, _, s) = run_model(model, model.settings.n_steps, u64::MAX, |_, _| {});
        walls.push(t.elapsed().as_secs_f64());
        assert!(matches!(out, Outcome::Completed { .. }), "{out:?}");
        stats = s;
    }
    walls.sort_by(f64::total_cmp);
    (walls[2], stats)
}

fn implicit(sc: &Scenario, dt: f64) -> Model {
    let mut sc = sc.clone();
    sc.simulation.integrator = IntegratorChoice::GeneralizedAlpha;
    sc.simulation.time_step = dt;
    Model::build(&sc, "bench").unwrap()
}

/// RK4's median time per step (s) at the scenario's own step, over 20 000 steps.
fn rk4_per_step(sc: &Scenario) -> f64 {
    let mut sc = sc.clone();
    sc.simulation.end_time = 20_000.0 * sc.simulation.time_step;
    let (w, s) = solve(&Model::build(&sc, "bench").unwrap());
    w / s.steps as f64
}

fn report(name: &str, sc: &Scenario, dt: f64) {
    let m = implicit(sc, dt);
    let (w, s) = solve(&m);
    let rk4 = rk4_per_step(sc);
    let rk4_total = rk4 * (sc.simulation.end_time / sc.simulation.time_step).ceil();
    println!(
        "{name:<28} {:>6} {:>8.1e} {:>9.2} {:>8.2} {:>7} {:>7} {:>10.3} {:>10.1} {:>8.0}",
        m.n_red(),
        dt,
        w * 1e3,
        s.newton_iterations as f64 / s.steps as f64,
        s.factorizations,
        s.split_steps,
        rk4 * 1e6,
        rk4_total,
        rk4_total / w
    );
}

fn main() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let load = |f: &str| Scenario::from_file(&root.join("sweeps").join(f)).unwrap();
    if std::env::args().any(|a| a == "--peer") {
        // Exudyn's cantilever: no rigid zones, EA = 1.8e9 N, 0.5 s at 1e-4 s
        let text = common::cantilever_scenario(
            4,
            0.0,
            0.5,
            1e-4,
            "integrator = \"generalized_alpha\"",
            "",
        )
        .replace("ea = 1.8e7", "ea = 1.8e9");
        let m = Model::build(&Scenario::from_toml_str(&text, "peer").unwrap(), "peer").unwrap();
        let (w, s) = solve(&m);
        println!(
            "flexlink generalized_alpha elements=4 dof={} dt=1e-4 steps={}: median {:.3} ms, {:.2} Newton iterations/step, {} factorizations",
            m.n_red(),
            s.steps,
            w * 1e3,
            s.newton_iterations as f64 / s.steps as f64,
            s.factorizations
        );
        return;
    }
    println!(
        "{:<28} {:>6} {:>8} {:>9} {:>8} {:>7} {:>7} {:>10} {:>10} {:>8}",
        "generalized-α (ρ∞ = 0.9)",
        "dof",
        "dt (s)",
        "wall ms",
        "iter/st",
        "factor",
        "split",
        "RK4 µs/st",
        "RK4 s",
        "speed-up"
    );
    report("Example 1 (0.5 s)", &load("example1.toml"), 1e-4);
    report(
        "Example 1 conventional",
        &load("example1-conventional.toml"),
        1e-4,
    );
    report("Example 2 (2 s)", &load("example2.toml"), 1e-4);
    report(
        "Example 2 conventional",
        &load("example2-conventional.toml"),
        1e-4,
    );
    report("Example 3 (6 s)", &load("example3.toml"), 1e-3);
    report(
        "Example 3 conventional",
        &load("example3-conventional.toml"),
        1e-3,
    );
}
