//! The core's measured floating-point peak, for the arithmetic floor of an
//! RK4 step (docs/performance.md): many independent multiply–add chains, in the
//! instruction set this crate is built for (the default x86-64 target: SSE2,
//! two doubles per instruction, no fused multiply-add), the same with one
//! chain per accumulator only (scalar), and on AVX registers as the batch
//! lanes use them (separate multiply and add) and with fused multiply–adds
//! (AVX2 + FMA), chosen at run time where the processor has them.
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

/// Flops per second of 12 independent `a = a·b + c` chains on AVX
/// registers (4 lanes): with separate multiply and add instructions, as the
/// batch lanes compute, or with fused multiply–adds (`fma`). `None` where the
/// processor lacks the instructions.
#[cfg(target_arch = "x86_64")]
fn rate_avx(fma: bool) -> Option<f64> {
    let ok = is_x86_feature_detected!("avx") && (!fma || is_x86_feature_detected!("fma"));
    // SAFETY: the instructions were detected just above
    ok.then(|| unsafe {
        if fma {
            chains_fma()
        } else {
            chains_avx()
        }
    })
}

#[cfg(not(target_arch = "x86_64"))]
fn rate_avx(_fma: bool) -> Option<f64> {
    None
}

/// The timing loop of [`rate_avx`]: `step` updates one register.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn chains(step: impl Fn(std::arch::x86_64::__m256d) -> std::arch::x86_64::__m256d) -> f64 {
    use std::arch::x86_64::__m256d;
    // SAFETY: [f64; 4] and __m256d have the same size
    let one = unsafe { std::mem::transmute::<[f64; 4], __m256d>([1.0; 4]) };
    let mut acc = [one; 12];
    let iters = 20_000_000 / (4 * 12);
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for _ in 0..iters {
            for a in acc.iter_mut() {
                *a = step(*a);
            }
        }
        black_box(&acc);
        best = best.min(t.elapsed().as_secs_f64());
    }
    (2 * 4 * 12 * iters) as f64 / best
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn chains_avx() -> f64 {
    use std::arch::x86_64::*;
    let b = black_box(_mm256_set1_pd(0.999_999_9));
    let c = black_box(_mm256_set1_pd(1e-9));
    chains(|a| _mm256_add_pd(_mm256_mul_pd(a, b), c))
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx,fma")]
fn chains_fma() -> f64 {
    use std::arch::x86_64::*;
    let b = black_box(_mm256_set1_pd(0.999_999_9));
    let c = black_box(_mm256_set1_pd(1e-9));
    chains(|a| _mm256_fmadd_pd(a, b, c))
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
    let show = |r: Option<f64>| {
        r.map_or("not available".into(), |r| {
            format!("{:6.2} GFLOP/s", r / 1e9)
        })
    };
    println!("AVX mul + add, 12 chains:   {}", show(rate_avx(false)));
    println!("AVX + FMA, 12 chains:       {}", show(rate_avx(true)));
}
