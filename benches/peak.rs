//! The core's measured floating-point peak, for the arithmetic floor of an
//! RK4 step (docs/performance.md): many independent multiply–add chains, in the
//! instruction set this crate is built for (the default x86-64 target: SSE2,
//! two doubles per instruction, no fused multiply-add), and the same with
//! one chain per accumulator only (scalar).
//!
//! Run: `cargo bench --bench peak`.

use std::hint::black_box;
use std::time::Instant;

/// Flops per second of `chains` independent `a = a·b + c` updates on
/// `[f64; W]` lanes (2 flops per lane per update).
fn rate<const W: usize, const C: usize>() -> f64 {
    let b = black_box([0.999_999_9; W]);
    let c = black_box([1e-9; W]);
    let mut acc = [[1.0f64; W]; C];
    let iters = 20_000_000 / (W * C);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..iters {
            for a in acc.iter_mut() {
                for l in 0..W {
                    a[l] = a[l] * b[l] + c[l];
                }
            }
        }
        black_box(&acc);
        best = best.min(t.elapsed().as_secs_f64());
    }
    (2 * W * C * iters) as f64 / best
}

/// [`rate`] on the batch lanes' `F4` (one AVX register where the build has
/// AVX), 12 chains.
fn rate_f4() -> f64 {
    use flexlink_solver::lanes::{Lane, F4};
    let b = black_box(F4::splat(0.999_999_9));
    let c = black_box(F4::splat(1e-9));
    let mut acc = [F4::splat(1.0); 12];
    let iters = 20_000_000 / (4 * 12);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..iters {
            for a in acc.iter_mut() {
                *a = *a * b + c;
            }
        }
        black_box(&acc);
        best = best.min(t.elapsed().as_secs_f64());
    }
    (2 * 4 * 12 * iters) as f64 / best
}

fn main() {
    println!(
        "scalar, 1 chain:            {:6.2} GFLOP/s",
        rate::<1, 1>() / 1e9
    );
    println!(
        "scalar, 8 chains:           {:6.2} GFLOP/s",
        rate::<1, 8>() / 1e9
    );
    println!(
        "2 lanes (SSE2), 8 chains:   {:6.2} GFLOP/s",
        rate::<2, 8>() / 1e9
    );
    println!(
        "4 lanes, 8 chains:          {:6.2} GFLOP/s",
        rate::<4, 8>() / 1e9
    );
    println!(
        "F4 (batch lanes), 12 chains: {:6.2} GFLOP/s",
        rate_f4() / 1e9
    );
}
