//! Batch lanes (`flexlink_solver::batch`): a run's outcome and history are
//! those of the scalar path, bit for bit, in every lane beside any
//! neighbours, on either instruction set, and when its lane is refilled;
//! the topologies the lanes take and refuse.

use crate::common::{cantilever_toml, model};
use flexlink_solver::batch::{simulate_batch, simulate_lanes, topology};
use flexlink_solver::lanes::Isa;
use flexlink_solver::{simulate_until, Cancel, History, Model, Outcome};

/// The scenarios of [`varied`].
fn texts() -> [String; 5] {
    [
        cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.01),
        cantilever_toml(0.0, 4, 1.8e7, 0.2, 1.6e-4, 2e-6, 0.012),
        cantilever_toml(0.02, 4, 1.8e7, 0.1, 1.6e-4, 6e-6, 0.01),
        cantilever_toml(0.03, 4, 3.0e7, 0.0, 0.0, 1.5e-6, 0.008).replace("fy = 1.0", "fy = -2.5"),
        cantilever_toml(0.04, 4, 1.8e7, 0.1, 1.0e-4, 1.25e-6, 0.0113),
    ]
}

/// Cantilevers of one topology (4 elements, eq. (6)) that differ in every
/// number the lanes keep apart: rigid zones, EA, damping, load, time step,
/// end time, sample interval; one steps above its RK4 limit and blows up.
fn varied(strain: &str) -> Vec<Model> {
    texts()
        .iter()
        .map(|t| {
            model(&t.replace(
                "elements = 4",
                &format!("elements = 4\naxial_strain = \"{strain}\""),
            ))
        })
        .collect()
}

/// Every sample time, column, count and the outcome, bit for bit.
fn assert_same(a: &(Outcome, History), b: &(Outcome, History), what: &str) {
    assert_eq!(a.0, b.0, "{what}: outcome");
    assert_eq!(a.1.stats, b.1.stats, "{what}: counts");
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.1.t), bits(&b.1.t), "{what}: sample times");
    assert_eq!(a.1.columns.len(), b.1.columns.len(), "{what}: columns");
    for (k, (ca, cb)) in a.1.columns.iter().zip(&b.1.columns).enumerate() {
        assert_eq!(bits(ca), bits(cb), "{what}: column {}", a.1.signals[k].name);
    }
}

/// Each model alone on the scalar path.
fn alone(models: &[Model]) -> Vec<(Outcome, History)> {
    models
        .iter()
        .map(|m| simulate_until(m, &Cancel::never()))
        .collect()
}

/// Each run alone on the scalar path, then in every lane of batches on
/// `isa` beside each choice of neighbours (a rotation of the others).
fn check_lanes(isa: Isa, models: &[Model]) {
    if !isa.is_available() {
        eprintln!("{isa:?} is not available on this processor: not checked");
        return;
    }
    let alone = alone(models);
    assert!(
        alone
            .iter()
            .any(|r| matches!(r.0, Outcome::Unstable { .. })),
        "one run blows up"
    );
    assert!(alone
        .iter()
        .any(|r| matches!(r.0, Outcome::Completed { .. })));
    let n = models.len();
    for shift in 0..n {
        let w = isa.lanes();
        let batch: Vec<&Model> = (0..w).map(|l| &models[(shift + l) % n]).collect();
        let got = simulate_lanes(isa, &batch, &Cancel::never());
        for (l, r) in got.iter().enumerate() {
            let i = (shift + l) % n;
            assert_same(r, &alone[i], &format!("model {i} in lane {l} of {w}"));
        }
    }
    // fewer runs than lanes
    let got = simulate_lanes(isa, &[&models[1]], &Cancel::never());
    assert_same(&got[0], &alone[1], "one run on its own lanes");
}

#[test]
fn two_lanes_reproduce_the_scalar_runs_bit_for_bit() {
    check_lanes(Isa::Vec128, &varied("paper"));
}

#[test]
fn four_lanes_reproduce_the_scalar_runs_bit_for_bit() {
    check_lanes(Isa::Avx, &varied("paper"));
}

#[test]
fn lanes_of_chord_elements_reproduce_the_scalar_runs() {
    check_lanes(Isa::Avx, &varied("chord"));
    check_lanes(Isa::Vec128, &varied("chord"));
}

/// [`varied`]'s cantilevers with rigid zones in the conventional
/// formulation: the zones are rigid bodies on the chain's end nodes.
fn conventional() -> Vec<Model> {
    texts()
        .iter()
        .filter(|t| !t.contains("rigid_left = 0e0"))
        .map(|t| {
            model(&t.replace(
                "[simulation]",
                "formulation = \"conventional\"\n[simulation]",
            ))
        })
        .collect()
}

#[test]
fn lanes_of_the_conventional_formulation_reproduce_the_scalar_runs() {
    let models = conventional();
    assert_eq!(models.len(), 4);
    assert!(
        models.iter().all(|m| m.conventional.bodies.len() == 2),
        "rigid bodies at both ends"
    );
    check_lanes(Isa::Avx, &models);
    check_lanes(Isa::Vec128, &models);
    check_refill(Isa::Vec128, conventional());
}

/// More runs than lanes, of different lengths (one blows up early): each
/// lane takes the next run when its own ends.
fn check_refill(isa: Isa, mut models: Vec<Model>) {
    let more: Vec<Model> = models.iter().rev().cloned().collect();
    let short = model(&cantilever_toml(0.01, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 2e-6));
    models.extend(more);
    if topology(&short) == topology(&models[0]) {
        models.push(short);
    }
    let refs: Vec<&Model> = models.iter().collect();
    let alone = alone(&models);
    let got = simulate_lanes(isa, &refs, &Cancel::never());
    assert_eq!(got.len(), models.len());
    for (i, (r, a)) in got.iter().zip(&alone).enumerate() {
        assert_same(r, a, &format!("run {i} of a refilled {isa:?} batch"));
    }
}

#[test]
fn refilled_lanes_reproduce_the_scalar_runs() {
    check_refill(Isa::Vec128, varied("paper"));
    if Isa::Avx.is_available() {
        check_refill(Isa::Avx, varied("paper"));
    }
}

/// The lanes' instruction set is chosen when the program runs: AVX exactly
/// where the processor reports it (Linux's `/proc/cpuinfo`).
#[test]
fn the_instruction_set_is_the_processors() {
    let Ok(info) = std::fs::read_to_string("/proc/cpuinfo") else {
        return;
    };
    let Some(flags) = info.lines().find(|l| l.starts_with("flags")) else {
        return;
    };
    let avx = cfg!(target_arch = "x86_64") && flags.split_whitespace().any(|f| f == "avx");
    assert_eq!(Isa::detect() == Isa::Avx, avx, "{flags}");
    assert_eq!(Isa::detect().lanes(), if avx { 4 } else { 2 });
    assert!(Isa::Vec128.is_available());
}

#[test]
fn a_batch_of_any_size_returns_each_run_in_order() {
    let models = varied("paper");
    let refs: Vec<&Model> = models.iter().collect();
    let got = simulate_batch(&refs, &Cancel::never());
    assert_eq!(got.len(), models.len());
    for (i, (m, r)) in models.iter().zip(&got).enumerate() {
        assert_same(
            r,
            &simulate_until(m, &Cancel::never()),
            &format!("model {i}"),
        );
    }
}

#[test]
fn a_cancelled_batch_stops_where_a_scalar_run_stops() {
    let m = model(&cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.01));
    let cancel = Cancel::new();
    cancel.cancel();
    let alone = simulate_until(&m, &cancel);
    assert!(
        matches!(alone.0, Outcome::Cancelled { steps: 1024, .. }),
        "{:?}",
        alone.0
    );
    let got = simulate_lanes(Isa::Vec128, &[&m, &m], &cancel);
    assert_same(&got[0], &alone, "cancelled lane 0");
    assert_same(&got[1], &alone, "cancelled lane 1");
}

#[test]
fn lanes_take_clamped_chains_under_loads_only() {
    let base = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 0.01);
    let top = topology(&model(&base)).expect("a cantilever under a step at 0 takes lanes");
    assert_eq!(top.elements, 4);
    let eight = topology(&model(&base.replace("elements = 4", "elements = 8"))).unwrap();
    assert_ne!(top, eight, "the number of elements is part of the topology");
    let conventional = base.replace(
        "[simulation]",
        "formulation = \"conventional\"\n[simulation]",
    );
    let conv = topology(&model(&conventional)).expect("a conventional cantilever takes lanes");
    assert_ne!(top, conv, "the formulation is part of the topology");
    assert_eq!(conv.bodies.len(), 2, "its two rigid zones: {conv:?}");
    let scalar = [
        (
            "a pinned base",
            base.replace("support = \"clamped\"", "support = \"pinned\""),
        ),
        (
            "generalized-α",
            base.replace(
                "[simulation]",
                "[simulation]\nintegrator = \"generalized_alpha\"",
            ),
        ),
        (
            "a step inside the run",
            base.replace("t0 = 0.0", "t0 = 0.004"),
        ),
    ];
    for (what, text) in scalar {
        assert_eq!(
            topology(&model(&text)),
            None,
            "{what} takes the scalar path"
        );
    }
}
