//! No heap allocation inside the time-stepping loop: a counting global
//! allocator (per thread, so parallel tests do not interfere) sees zero
//! allocations over a thousand RK4 steps, for both mass solvers.

use crate::common::{cantilever_toml, model};
use flexlink_solver::integrate::Integrator;
use flexlink_solver::simulate::{with_run, Run, RunVisitor};
use flexlink_solver::system::ModelSystem;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCS.with(|c| c.get())
}

/// 1000 steps of `m` after a warm-up: the allocations counted.
fn allocations_in_steps(m: &flexlink_solver::Model) -> u64 {
    struct Count;
    impl<'m> RunVisitor<'m> for Count {
        type Output = u64;
        fn visit<S: ModelSystem, I: Integrator>(self, mut run: Run<'m, S, I>) -> u64 {
            run.run_with(10, u64::MAX, |_, _| {}); // warm up
            let before = allocations();
            let out = run.run_with(1000, u64::MAX, |_, _| {});
            assert!(
                matches!(out, flexlink_solver::Outcome::Completed { .. }),
                "{out:?}"
            );
            allocations() - before
        }
    }
    with_run(m, Count)
}

#[test]
fn conventional_steps_with_constraints_and_projection_do_not_allocate() {
    // pinned two-link chain: rigid bodies, a pin and a joint as equations,
    // a motion at the joint kept as an angle equation, the projection
    let link = "\n[[link]]\nlength = 0.4\nea = 1.8e7\nei = 13.5\nmass_per_length = 0.72\nalpha = 0.1\nrigid_left = 0.03\nrigid_right = 0.03\nelements = 2\n";
    let text = format!(
        "formulation = \"conventional\"\n[simulation]\nend_time = 0.01\ntime_step = 1e-6\n[base]\nsupport = \"pinned\"\n{link}{link}[[actuator]]\njoint = 1\nkind = \"motion\"\nmotion = {{ kind = \"quintic\", angle = 0.3, rise_time = 0.01 }}\n"
    );
    let m = model(&text);
    assert_eq!(m.conventional.n_equations(), 5);
    let n = allocations_in_steps(&m);
    assert_eq!(n, 0, "{n} allocations in 1000 conventional steps");
}

#[test]
fn rk4_steps_do_not_allocate() {
    for solver in ["block_tridiagonal", "banded", "dense"] {
        let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-2).replace(
            "[simulation]",
            &format!("[simulation]\nmass_solver = \"{solver}\""),
        );
        let m = model(&text);
        let n = allocations_in_steps(&m);
        assert_eq!(n, 0, "{solver}: {n} allocations in 1000 steps");
        let after = allocations();
        // the counter works: an allocation is seen
        let v = std::hint::black_box(vec![1u8; 16]);
        assert!(
            allocations() > after,
            "counter sees allocations ({})",
            v.len()
        );
    }
}

#[test]
fn rk4_steps_cut_at_jumps_do_not_allocate() {
    // a pulse load whose three jumps fall inside steps of the counted 1000
    let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, 1e-2).replace(
        "{ kind = \"step\", t0 = 0.0 }",
        "{ kind = \"pulse\", t0 = 3.33e-5, t1 = 5.055e-4, t2 = 7.7e-4 }",
    );
    let m = model(&text);
    assert_eq!(m.jumps, [3.33e-5, 5.055e-4, 7.7e-4]);
    let n = allocations_in_steps(&m);
    assert_eq!(n, 0, "{n} allocations in 1000 steps with jumps");
}

#[test]
fn generalized_alpha_steps_do_not_allocate() {
    // the proposed formulation (mass-form matrix, made at the first step of
    // the warm-up) and the conventional one (accelerations' form)
    for formulation in ["proposed", "conventional"] {
        let text = cantilever_toml(0.05, 4, 1.8e9, 0.1, 1.6e-4, 1e-4, 1.0).replace(
            "[simulation]",
            &format!(
                "formulation = \"{formulation}\"\n[simulation]\nintegrator = \"generalized_alpha\""
            ),
        );
        let m = model(&text);
        let n = allocations_in_steps(&m);
        assert_eq!(
            n, 0,
            "{formulation}: {n} allocations in 1000 generalized-α steps"
        );
    }
}

/// The batch lanes allocate when a batch starts and when it ends, never per
/// step: four lanes of 3 000 steps allocate as often as four of 1 000 (two
/// samples each).
#[test]
fn batch_lane_steps_do_not_allocate() {
    use flexlink_solver::batch::simulate_lanes;
    use flexlink_solver::lanes::Isa;
    let count = |end: f64| {
        let text = cantilever_toml(0.05, 4, 1.8e7, 0.1, 1.6e-4, 1e-6, end);
        let text: String = text
            .lines()
            .map(|l| {
                if l.starts_with("sample_interval") {
                    format!("sample_interval = {end:e}\n")
                } else {
                    format!("{l}\n")
                }
            })
            .collect();
        let m = model(&text);
        let never = flexlink_solver::Cancel::never();
        let before = allocations();
        let out = simulate_lanes(Isa::detect(), &[&m, &m, &m, &m], &never);
        let n = allocations() - before;
        assert!(
            out.iter().all(
                |(o, h)| matches!(o, flexlink_solver::Outcome::Completed { .. }) && h.t.len() == 2
            ),
            "{:?}",
            out[0].0
        );
        n
    };
    let (short, long) = (count(1e-3), count(3e-3));
    assert!(short > 0);
    assert_eq!(long, short, "allocations grow with the steps");
}
