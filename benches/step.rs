//! Cost of one RK4 step (four mass assemblies + factorizations + solves +
//! force evaluations) against model size: one link of Example 1 with 2 to 64
//! elements, and the three-link arm of Example 3, for each mass solver.
//!
//! Run: `cargo bench --bench step` (prints a table; no assertions). Also
//! `cargo bench --bench step -- --peer`: only Example 1's 4-element
//! cantilever without rigid zones at the peer comparison's step (2.5e-7 s,
//! 200 000 steps, no output), as `benches/peer.sh` uses it. With
//! `-- --svg DIR` the table is also drawn, as `DIR/step-cost.svg` and `.png`
//! (the figure in docs/performance.md: `cargo bench --bench step -- --svg docs/figures`).

#[path = "common.rs"]
mod common;

use flexlink_solver::integrate::Rk4;
use flexlink_solver::simulate::Run;
use flexlink_solver::system::Proposed;
use flexlink_solver::{Model, Scenario};

/// Median ns per step of `model` with `solver`, over batches of `steps`.
fn ns_per_step(text: &str, steps: u64) -> (f64, usize, usize) {
    let sc = Scenario::from_toml_str(text, "bench").unwrap();
    let model = Model::build(&sc, "bench").unwrap();
    let mut run = Run::new(&model, Proposed::new(&model), Rk4::new(model.n_red()));
    let (_, med) = common::time_ns(
        || {
            let out = run.run_with(steps, u64::MAX, |_, _| {});
            assert!(
                matches!(out, flexlink_solver::Outcome::Completed { .. }),
                "{out:?}"
            );
        },
        7,
        60.0,
    );
    (med / steps as f64, model.n_red(), model.reduction.bandwidth)
}

fn main() {
    if std::env::args().any(|a| a == "--peer") {
        let text = common::peer_cantilever();
        let sc = Scenario::from_toml_str(&text, "peer").unwrap();
        let model = Model::build(&sc, "peer").unwrap();
        let mut times = Vec::new();
        for _ in 0..3 {
            let mut run = Run::new(&model, Proposed::new(&model), Rk4::new(model.n_red()));
            let t = std::time::Instant::now();
            let out = run.run_with(model.settings.n_steps, u64::MAX, |_, _| {});
            let w = t.elapsed().as_secs_f64();
            assert!(matches!(out, flexlink_solver::Outcome::Completed { .. }));
            times.push(w);
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let per = times[1] / model.settings.n_steps as f64;
        println!(
            "flexlink elements=4 dof={} dt={} steps={} damped: median {:.3} us/step, {:.1} ns/(step*dof)",
            model.n_red(),
            model.settings.dt,
            model.settings.n_steps,
            per * 1e6,
            per * 1e9 / model.n_red() as f64
        );
        return;
    }
    let args: Vec<String> = std::env::args().collect();
    let svg_dir = args
        .iter()
        .position(|a| a == "--svg")
        .and_then(|i| args.get(i + 1))
        .map(std::path::PathBuf::from);
    let solvers = ["dense", "banded", "block_tridiagonal"];
    // (DOF, ns per step) of the single-link meshes, per solver
    let mut curves: [Vec<(f64, f64)>; 3] = Default::default();
    println!(
        "{:>10} {:>5} {:>4} {:>14} {:>14} {:>14} {:>13}",
        "model", "dof", "bw", "dense ns/step", "banded ns/step", "block ns/step", "block ns/dof"
    );
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let ex3 = std::fs::read_to_string(root.join("sweeps/example3.toml")).unwrap();
    let mut models: Vec<(String, Option<u32>)> = [2u32, 4, 8, 12, 16, 32, 64]
        .iter()
        .map(|&n| (format!("{n} el"), Some(n)))
        .collect();
    models.push(("Example 3".into(), None));
    for (name, elements) in &models {
        let mut row = Vec::new();
        let (mut dof, mut bw) = (0, 0);
        for solver in solvers {
            let text = match elements {
                Some(n) => common::cantilever(*n, solver),
                None => ex3.replacen(
                    "[simulation]",
                    &format!("[simulation]\nmass_solver = \"{solver}\""),
                    1,
                ),
            };
            let (ns, d, b) = ns_per_step(&text, 100);
            row.push(ns);
            (dof, bw) = (d, b);
        }
        println!(
            "{name:>10} {dof:>5} {bw:>4} {:>14.1} {:>14.1} {:>14.1} {:>13.1}",
            row[0],
            row[1],
            row[2],
            row[2] / dof as f64
        );
        if elements.is_some() {
            for (c, ns) in curves.iter_mut().zip(&row) {
                c.push((dof as f64, *ns));
            }
        }
    }
    if let Some(dir) = svg_dir {
        draw(&curves, &dir);
    }
}

/// The cost curves as a two-panel figure: the band and block kernels on
/// linear axes (a straight line is linear growth), and all three solvers on
/// a logarithmic axis.
fn draw(curves: &[Vec<(f64, f64)>; 3], dir: &std::path::Path) {
    use flexlink_paper::plot::figures::{Figure, Legend, Line, Marker, Panel, Style};
    let names = ["faer dense LLᵀ", "band Cholesky", "block-tridiagonal LDLᵀ"];
    let colors = [(200, 60, 40), (40, 110, 200), (20, 20, 20)];
    let lines = |which: &[usize]| -> Vec<Line> {
        which
            .iter()
            .flat_map(|&k| {
                [
                    Line {
                        label: Some(names[k].into()),
                        points: curves[k].clone(),
                        color: colors[k],
                        style: Style::Solid,
                    },
                    Line {
                        label: None,
                        points: curves[k].clone(),
                        color: colors[k],
                        style: Style::Markers(Marker::Circle),
                    },
                ]
            })
            .collect()
    };
    let panel = |caption: &str, which: &[usize], log_y: bool| Panel {
        caption: Some(caption.into()),
        x_label: "reduced degrees of freedom".into(),
        y_label: "ns per RK4 step".into(),
        lines: lines(which),
        log_y,
        equal_axes: false,
        legend: Legend::UpperLeft,
    };
    let fig = Figure {
        name: "step-cost".into(),
        title: "Cost of one RK4 step, one link of 2 to 64 elements (cargo bench --bench step)"
            .into(),
        panels: vec![
            panel("(a) band and block kernels", &[1, 2], false),
            panel("(b) all three solvers, logarithmic", &[0, 1, 2], true),
        ],
        stats_what: String::new(),
        stats_reference: String::new(),
        stats: Vec::new(),
    };
    match flexlink_paper::plot::render::write(&fig, dir) {
        Ok(paths) => {
            for p in paths {
                println!("wrote {}", p.display());
            }
        }
        Err(e) => eprintln!("cannot draw the figure: {e}"),
    }
}
