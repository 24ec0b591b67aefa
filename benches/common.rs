//! Shared helpers of the benches: timing (batches of calls, median of
//! batches) and the cantilever scenarios. Each bench uses a part of them.
#![allow(dead_code)]

use std::time::Instant;

/// Median over `batches` of the mean time per call (ns) of `f`, each batch
/// sized to take roughly `target_ms`.
pub fn time_ns(mut f: impl FnMut(), batches: usize, target_ms: f64) -> (f64, f64) {
    // calibrate
    let mut n = 1u64;
    loop {
        let t = Instant::now();
        for _ in 0..n {
            f();
        }
        let e = t.elapsed().as_secs_f64() * 1e3;
        if e > target_ms / 4.0 || n > 1 << 30 {
            n = ((n as f64) * target_ms / e.max(1e-6)).max(1.0) as u64;
            break;
        }
        n *= 4;
    }
    let mut per: Vec<f64> = (0..batches)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .collect();
    per.sort_by(|a, b| a.partial_cmp(b).unwrap());
    (per[0], per[per.len() / 2])
}

/// Table I's cantilever (L = 0.8 m, EA = 1.8e7 N, EI = 13.5 N·m², 0.72 kg/m,
/// α = 0.1, β = 1.6e-4, a unit tip force) with `n` elements and rigid zones
/// `rigid` (m) at both ends, run for `end` s at step `dt`; `extra` lines go
/// into `[simulation]`. `prefix` is prepended to the table names
/// (`"scenario."` for the base scenario of a grid file).
pub fn cantilever_scenario(
    n: u32,
    rigid: f64,
    end: f64,
    dt: f64,
    extra: &str,
    prefix: &str,
) -> String {
    format!(
        r#"
[{prefix}simulation]
end_time = {end:e}
time_step = {dt:e}
{extra}
[[{prefix}link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
alpha = 0.1
beta = 1.6e-4
rigid_left = {rigid:e}
rigid_right = {rigid:e}
elements = {n}
[[{prefix}load]]
link = 1
fy = 1.0
"#
    )
}

/// The cantilever with `n` elements and 6.25 % rigid zones (40 % of an
/// element when the element is shorter than that), step 1e-10 s (stable at
/// every size), mass solver `solver`.
pub fn cantilever(n: u32, solver: &str) -> String {
    let rigid = (0.05f64).min(0.4 * 0.8 / n as f64);
    cantilever_scenario(
        n,
        rigid,
        1.0,
        1e-10,
        &format!("mass_solver = \"{solver}\""),
        "",
    )
}

/// The peer comparison's model (`benches/peer.sh`): Example 1's cantilever
/// without rigid zones, 4 elements, a unit step force at the tip, RK4 at
/// 2.5e-7 s for 200 000 steps (0.05 s), no output during the run.
pub fn peer_cantilever() -> String {
    cantilever_scenario(4, 0.0, 0.05, 2.5e-7, "", "")
}
