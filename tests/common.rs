//! Shared helpers: a seeded RNG, scenario builders, temporary folders and
//! the `sweep` command line.

use flexlink_solver::{Model, Scenario};

/// The energy balance of a history: the largest |KE + U − W + D − W_M| and
/// the largest KE + U over its samples (J).
pub fn energy_balance(h: &flexlink_solver::History) -> (f64, f64) {
    let c = |n: &str| h.column(n).unwrap();
    let (ke, u, w, d, wm) = (
        c("kinetic_energy"),
        c("strain_energy"),
        c("external_work"),
        c("dissipated_energy"),
        c("neglected_inertia_work"),
    );
    let mut bal: f64 = 0.0;
    let mut emax: f64 = 0.0;
    for k in 0..ke.len() {
        bal = bal.max((ke[k] + u[k] - w[k] + d[k] - wm[k]).abs());
        emax = emax.max(ke[k] + u[k]);
    }
    (bal, emax)
}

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

/// A free run's conservation figures, sampled every 2 500 steps.
pub struct FreeRun {
    /// Angular momentum about the origin at t = 0 (kg·m²/s).
    pub h0: f64,
    /// Largest |H − H₀| / |H₀|.
    pub h_drift: f64,
    /// Largest |E − E₀| / E₀, E = KE + U.
    pub e_drift: f64,
    /// Largest |E − W_M − E₀| / E₀ (the balance with the neglected inertia).
    pub e_closed: f64,
}

/// Runs `m` to its end time (no loads or torques expected) and measures the
/// drift of the angular momentum about the origin,
/// `H = Σ (x·p_y − y·p_x + p_θ)` with the generalized momenta `p = M·ẋ`
/// (also right for a rigid body on a node: `r × m·ċ + m·c·(e × ċ) + J_c·θ̇`),
/// and of the energy.
pub fn free_run(m: &Model) -> FreeRun {
    let mut h_mom = Vec::new();
    let mut energy = Vec::new();
    let (out, _, _) = flexlink_solver::simulate::run_model(m, m.settings.n_steps, 2500, |s, ws| {
        let (ke, u) = flexlink_solver::dynamics::energies(m, ws, s.t, &s.q, &s.qd);
        energy.push((ke + u, s.neglected_inertia_work()));
        let mm = flexlink_solver::statics::mass_matrix(m, &s.q);
        let n = m.n_red();
        let mut hm = 0.0;
        for r in 0..n {
            let p: f64 = (0..n).map(|c| mm[(r, c)] * s.qd[c]).sum();
            let d = m.reduction.red_to_full[r];
            let node = d / 3;
            hm += match d % 3 {
                0 => -ws.x[3 * node + 1] * p,
                1 => ws.x[3 * node] * p,
                _ => p,
            };
        }
        h_mom.push(hm);
    });
    assert!(
        matches!(out, flexlink_solver::Outcome::Completed { .. }),
        "{out:?}"
    );
    let h0 = h_mom[0];
    let e0 = energy[0].0;
    let worst = |f: &dyn Fn(&(f64, f64)) -> f64| energy.iter().map(f).fold(0.0, f64::max) / e0;
    FreeRun {
        h0,
        h_drift: h_mom.iter().map(|v| (v - h0).abs()).fold(0.0, f64::max) / h0.abs(),
        e_drift: worst(&|(e, _)| (e - e0).abs()),
        e_closed: worst(&|(e, w)| (e - w - e0).abs()),
    }
}

/// A fresh, empty temporary folder `flexlink-<group>-<pid>-<name>`.
pub fn tmpdir(group: &str, name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("flexlink-{group}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes `text` to `dir/name`; returns the path.
pub fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs `sweep ARGS…` in-process; the exit code or the error.
pub fn sweep(args: &[&str]) -> Result<i32, flexlink_sweep::SweepError> {
    use clap::Parser;
    let mut v = vec!["sweep"];
    v.extend_from_slice(args);
    flexlink_sweep::cli::run(flexlink_sweep::cli::Cli::try_parse_from(v).unwrap())
}

/// The inline `[scenario]` of a grid file: the Table I cantilever with
/// EA = 1.8e7 N, 4 elements, no rigid zones, a unit step tip force, run for
/// `end` s at 1e-6 s, sampled every `sample` s.
pub fn grid_scenario(end: f64, sample: f64) -> String {
    format!(
        r#"
[scenario.simulation]
end_time = {end}
time_step = 1e-6
sample_interval = {sample:e}

[[scenario.link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
alpha = 0.1
beta = 1.6e-4
elements = 4

[[scenario.load]]
link = 1
fy = 1.0
profile = {{ kind = "step", t0 = 0.0 }}
"#
    )
}

/// max |a_k − b_k| over two equally long series.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "series of different lengths");
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}
