//! Shared helpers: a seeded RNG and scenario builders.

use flexlink_solver::{Model, Scenario};

/// xorshift64* — deterministic, seeded.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }
    /// Uniform in [0, 1).
    pub fn unif(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64) / (1u64 << 53) as f64
    }
    /// Uniform in [a, b).
    pub fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.unif()
    }
}

/// Table I cantilever with the given rigid zones (m), elements, EA, damping,
/// time step and end time; unit step force in +y at the tip.
#[allow(clippy::too_many_arguments)]
pub fn cantilever_toml(
    rigid: f64,
    elements: u32,
    ea: f64,
    alpha: f64,
    beta: f64,
    dt: f64,
    end: f64,
) -> String {
    format!(
        r#"
[simulation]
end_time = {end:e}
time_step = {dt:e}
sample_interval = {si:e}

[base]
support = "clamped"

[[link]]
length = 0.8
ea = {ea:e}
ei = 13.5
mass_per_length = 0.72
alpha = {alpha:e}
beta = {beta:e}
rigid_left = {rigid:e}
rigid_right = {rigid:e}
elements = {elements}

[[load]]
link = 1
at = "tip"
fy = 1.0
profile = {{ kind = "step", t0 = 0.0 }}
"#,
        si = (end / 200.0).max(dt)
    )
}

pub fn model(text: &str) -> Model {
    let sc = Scenario::from_toml_str(text, "test.toml").expect("valid scenario");
    Model::build(&sc, "test.toml").expect("model")
}

/// Analytic tip deflection (m) of a cantilever of length `l` with a rigid
/// root zone `a` and rigid tip zone `b` under a transverse tip force `p`:
/// the flexible part (length `lf = l − a − b`) carries shear `p` and moment
/// `p·b` at its end, so `δ = p/EI·(lf³/3 + b·lf²/2) + b·p/EI·(lf²/2 + b·lf)`.
pub fn analytic_tip_deflection(l: f64, a: f64, b: f64, ei: f64, p: f64) -> f64 {
    let lf = l - a - b;
    p / ei * (lf.powi(3) / 3.0 + b * lf * lf + b * b * lf)
}
