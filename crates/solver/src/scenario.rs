//! Scenario: the plain-data description of one simulation, read from TOML.
//!
//! A scenario file holds the links of the manipulator, the base support, the
//! nodal loads, the initial state and the run settings. Every field is in SI
//! units (m, N, N·m, N·m², kg/m, rad, rad/s, s). Unknown fields are refused
//! (`deny_unknown_fields`), and [`Scenario::validate`] checks every rule before
//! anything is computed; errors name the file, the field and the rule.
//!
//! ```toml
//! [simulation]
//! end_time = 0.5          # s
//! time_step = 2.0e-8      # s
//! sample_interval = 1e-3  # s, output sampling
//!
//! [base]
//! support = "clamped"     # or "pinned"
//!
//! [[link]]
//! length = 0.8            # m
//! ea = 1.8e9              # N
//! ei = 13.5               # N·m²
//! mass_per_length = 0.72  # kg/m
//! alpha = 0.1             # 1/s
//! beta = 1.6e-4           # s
//! rigid_left = 0.05       # m
//! rigid_right = 0.05      # m
//! elements = 4
//!
//! [[load]]
//! link = 1
//! at = "tip"
//! fy = 1.0                # N
//! profile = { kind = "step", t0 = 0.0 }
//! ```

use crate::error::{ScenarioError, Violation};
use serde::{Deserialize, Serialize};

mod names;
pub use names::NAMED_FIELDS;

/// Largest scenario or grid file read (4 MiB): the shipped files are a few
/// kB, and TOML parsing takes about 0.2 s and 50 MB per MiB of one long line.
pub const MAX_INPUT_BYTES: u64 = 4 << 20;

/// Reads an input file as text: at most [`MAX_INPUT_BYTES`] + 1 bytes are
/// read (so `/dev/zero` or a huge file is refused at once, in bounded
/// memory), larger input is refused, and so is text that is not UTF-8.
///
/// The file is opened without blocking, so that a named pipe nobody writes
/// to reads as empty (and is refused as a scenario) instead of hanging;
/// a pipe with a writer (`/dev/stdin`, `<(…)`) is read to its end.
pub fn read_input(path: &std::path::Path) -> Result<String, crate::error::InputError> {
    let bytes = read_input_bytes(path)?;
    String::from_utf8(bytes).map_err(|e| crate::error::InputError::NotUtf8 {
        offset: e.utf8_error().valid_up_to(),
    })
}

/// Reads an input file's bytes as [`read_input`] does (at most
/// [`MAX_INPUT_BYTES`], a named pipe without a writer reads as empty), for
/// inputs that are not text (a grid's Parquet cases file).
pub fn read_input_bytes(path: &std::path::Path) -> Result<Vec<u8>, crate::error::InputError> {
    use crate::error::InputError;
    use std::io::Read;
    let io = |e: std::io::Error| InputError::Io(e.to_string());
    let file = open_nonblocking(path).map_err(io)?;
    let mut bytes = Vec::new();
    let mut reader = file.take(MAX_INPUT_BYTES + 1);
    let mut chunk = [0u8; 64 * 1024];
    loop {
        match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(k) => bytes.extend_from_slice(&chunk[..k]),
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                std::thread::sleep(std::time::Duration::from_millis(1))
            }
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io(e)),
        }
    }
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(InputError::TooLarge {
            limit: MAX_INPUT_BYTES,
        });
    }
    Ok(bytes)
}

/// Opens `path` for reading with `O_NONBLOCK` (no effect on regular files;
/// on a named pipe, `open` does not wait for a writer).
fn open_nonblocking(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        #[cfg(any(target_os = "linux", target_os = "android"))]
        const O_NONBLOCK: i32 = 0o4000;
        #[cfg(not(any(target_os = "linux", target_os = "android")))]
        const O_NONBLOCK: i32 = 0x0004; // macOS and the BSDs
        options.custom_flags(O_NONBLOCK);
    }
    options.open(path)
}

/// Physical ranges of the fields. Every field of a scenario is a finite
/// number in a range wide enough for any manipulator the model describes
/// (from a hair-thin micro-cantilever to a 10 km cable), and narrow enough
/// that nothing the solver computes from them overflows or underflows:
/// with element lengths down to 1e-6 m / 2 000 elements, element stiffnesses
/// `EI/le³` stay below 1e45, eigenvalues of the Jacobian below 1e40 and
/// their squares far from f64's 1e308; and degenerate values (a length of
/// 1e300 m, a stiffness of 1e308) are refused with the field's name instead
/// of being run into "unstable at t = 0".
///
/// Link length, rigid zones and `|base.x|`, `|base.y|` (m): from
/// [`MIN_LENGTH`] (1 µm) to [`MAX_LENGTH`] (10 km).
pub const MIN_LENGTH: f64 = 1e-6;
/// See [`MIN_LENGTH`].
pub const MAX_LENGTH: f64 = 1e4;
/// `ea` (N), `ei` (N·m²) and a flexible joint's `radial_stiffness` (N/m):
/// from [`MIN_STIFFNESS`] (below a human hair's EI, 1e-8 N·m²) to
/// [`MAX_STIFFNESS`] (three orders above the EA of a 5 m² steel section,
/// 1e12 N). Also the largest `radial_damping`, `kp` and `kd`.
pub const MIN_STIFFNESS: f64 = 1e-9;
/// See [`MIN_STIFFNESS`].
pub const MAX_STIFFNESS: f64 = 1e15;
/// `mass_per_length` (kg/m): from [`MIN_MASS_PER_LENGTH`] (a 10 µm fibre
/// is 1e-7 kg/m) to [`MAX_MASS_PER_LENGTH`] (a steel section of 1e5 m²).
pub const MIN_MASS_PER_LENGTH: f64 = 1e-9;
/// See [`MIN_MASS_PER_LENGTH`].
pub const MAX_MASS_PER_LENGTH: f64 = 1e9;
/// Largest mass-proportional damping `alpha` (1/s); the paper uses 0.1.
pub const MAX_ALPHA: f64 = 1e9;
/// Largest stiffness-proportional damping `beta` (s); the paper uses 1.6e-4.
pub const MAX_BETA: f64 = 1e3;
/// Largest `|fx|`, `|fy|` (N), `|moment|` and actuator `|torque|` (N·m),
/// and `|value|` of a profile table.
pub const MAX_FORCE: f64 = 1e12;
/// Largest `|base.angle|`, motion `|angle|`, motion table `|value|` and
/// sine `|phase|` (rad).
pub const MAX_ANGLE: f64 = 1e4;
/// Largest `|initial.angular_velocity|` (rad/s).
pub const MAX_ANGULAR_VELOCITY: f64 = 1e6;
/// Largest `end_time`, `|t|` of a profile or motion time (t0, t1, t2, table
/// times) and `rise_time` (s): about 11.6 days.
pub const MAX_TIME: f64 = 1e6;
/// Smallest `time_step`, motion `rise_time` and spacing of a motion
/// table's times (s).
pub const MIN_TIME_STEP: f64 = 1e-12;
/// Largest sine `|frequency|` (Hz).
pub const MAX_FREQUENCY: f64 = 1e12;
/// Largest `blowup_factor`.
pub const MAX_BLOWUP_FACTOR: f64 = 1e6;

/// Largest element count of one link: the same as of the whole chain
/// ([`MAX_ELEMENTS`]).
pub const MAX_ELEMENTS_PER_LINK: u32 = MAX_ELEMENTS;
/// Largest element count of the whole chain (every link's `elements`
/// together): 4096 elements are about 12 300 reduced coordinates. Measured
/// (one link, Xeon @ 2.60 GHz, 10 RK4 steps and one sample): `sweep check`
/// 0.01 s and 10 MB at 5 000 elements; `sweep simulate` 0.18 s / 83 MB at
/// 1 000, 0.62 s / 380 MB at 5 000, 2.7 s / 1.5 GB at 20 000 elements (about
/// 75 kB per element, most of it the history file's writer: three columns
/// per node), 7.25 GB at 100 000 — so at this limit a run needs about
/// 310 MB besides its history ([`MAX_HISTORY_VALUES`]).
pub const MAX_ELEMENTS: u32 = 4096;
/// Largest number of values a run's history holds in memory (samples ×
/// signals, 8 bytes each: 800 MB); a run records three signals per node
/// and about five per link.
pub const MAX_HISTORY_VALUES: f64 = 1e8;
/// Largest number of links.
pub const MAX_LINKS: usize = 1_000;
/// Largest number of RK4 steps of one run (about a day at 1 µs per step).
pub const MAX_STEPS: f64 = 1e11;
/// Largest number of output samples of one run.
pub const MAX_SAMPLES: u64 = 10_000_000;

/// One simulation: model, loads, initial state and run settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Optional free-text title.
    #[serde(default)]
    pub title: Option<String>,
    /// Which model of the rigid zones: `"proposed"` (the paper's partly
    /// rigid elements, the default) or `"conventional"` (only the flexible
    /// parts meshed, rigid bodies at the end nodes, joints as constraint
    /// equations; see [`crate::model::conventional`]).
    #[serde(default, skip_serializing_if = "Formulation::is_proposed")]
    pub formulation: Formulation,
    /// Run settings.
    pub simulation: Simulation,
    /// Base support of the first link.
    #[serde(default)]
    pub base: Base,
    /// Links of the serial chain, from the base outwards (`[[link]]`).
    pub link: Vec<Link>,
    /// Nodal loads (`[[load]]`).
    #[serde(default)]
    pub load: Vec<Load>,
    /// Initial state; default: at rest in the undeformed configuration.
    #[serde(default)]
    pub initial: Initial,
    /// Joints between consecutive links (`[[joint]]`); default: a perfect
    /// revolute joint between every pair of consecutive links.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joint: Vec<Joint>,
    /// Torque actuators at the base or at joints (`[[actuator]]`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub actuator: Vec<Actuator>,
}

/// A revolute joint between link `between[0]` and link `between[1] = between[0] + 1`
/// (paper Fig. 3): the last node of the first and the first node of the second.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Joint {
    /// The two links, numbered from 1, e.g. `[1, 2]`.
    pub between: [u32; 2],
    /// "perfect" (the two nodes share x and y, eq. 17) or "flexible" (a radial
    /// spring and damper between them).
    #[serde(default)]
    pub kind: JointKind,
    /// Radial stiffness of a flexible joint (N/m), > 0.
    #[serde(default)]
    pub radial_stiffness: f64,
    /// Radial damping of a flexible joint (N·s/m), ≥ 0.
    #[serde(default)]
    pub radial_damping: f64,
}

/// Kind of revolute joint.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum JointKind {
    /// No clearance, infinite radial stiffness.
    #[default]
    Perfect,
    /// Radial spring and damper.
    Flexible,
}

/// An actuator at the base (`joint = 0`, between the ground and link 1) or
/// at joint k (between links k and k + 1). A perfect actuator (paper
/// section 2) applies a torque on the rotor — the outboard link's first node
/// — and the opposite on the stator — the inboard link's last node (the
/// ground at the base).
///
/// * `kind = "torque"`: `torque × profile(t)` (N·m);
/// * `kind = "motion"`: the relative angle follows `motion` exactly — a
///   rheonomic linear constraint eliminated in the reduction — and the torque
///   it takes is recovered as an output;
/// * `kind = "pd"`: `kp·(φ_ref − φ) + kd·(φ̇_ref − φ̇)` with `φ_ref = motion`.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Actuator {
    /// 0 for the base, k for the joint between links k and k + 1.
    pub joint: u32,
    /// "torque" (default), "motion" or "pd".
    #[serde(default)]
    pub kind: ActuatorKind,
    /// Torque amplitude of a torque actuator (N·m).
    #[serde(default)]
    pub torque: f64,
    /// Time profile multiplying the torque.
    #[serde(default)]
    pub profile: Profile,
    /// Prescribed relative angle (motion) or reference (pd).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// Proportional gain of a PD servo (N·m/rad), ≥ 0.
    #[serde(default)]
    pub kp: f64,
    /// Derivative gain of a PD servo (N·m·s/rad), ≥ 0.
    #[serde(default)]
    pub kd: f64,
}

/// Kind of actuator.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ActuatorKind {
    /// Prescribed torque.
    #[default]
    Torque,
    /// Prescribed relative angle.
    Motion,
    /// PD servo on the relative angle.
    Pd,
}

/// A prescribed relative angle φ(t) (rad) that starts at 0, at rest.
/// `s = (t − t0)/rise_time` clamped to [0, 1]:
/// * `parabolic`: constant acceleration then constant deceleration (the
///   parabolic-blend rise of Example 3), `φ = angle·2s²` for s ≤ ½,
///   `angle·(1 − 2(1 − s)²)` after;
/// * `cubic`: `angle·(3s² − 2s³)`; `quintic`: `angle·(10s³ − 15s⁴ + 6s⁵)`;
/// * `table`: piecewise linear through (t, value), `value[0] = 0`: `φ̇`
///   jumps at each point (an impulse the model drops: `φ̈ = 0` between the
///   points, and no impulse acts on the arm at them);
/// * `spline`: the C² cubic spline through (t, value), `t[0] = 0`,
///   `value[0] = 0`, at least two points; natural (`φ̈ = 0`) at an end
///   whose rate (`rate_start`, `rate_end`, rad/s) is not given, clamped at
///   an end whose rate is;
/// * `spin_up`: Kane, Ryan & Banerjee's (1987) spin-up from rest to `rate`
///   Ωs (rad/s) over `rise_time` Ts, from `t0`: with `τ = t − t0`,
///   `φ = (Ωs/Ts)·(τ²/2 + (Ts/2π)²·(cos(2πτ/Ts) − 1))` for `τ < Ts`, then
///   `Ωs·(τ − Ts/2)`; `φ̇` and `φ̈` are continuous (`φ̈ = 0` at both ends);
/// * `constant_speed`: `φ = rate·t` (the arm starts spinning rigidly at
///   `rate`).
///
/// Past the last point a table or spline holds its last value (`after =
/// "hold"`, the default; `φ̇` jumps to 0 there) or continues at its last
/// rate (`after = "continue"`).
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Motion {
    /// Parabolic blend.
    Parabolic {
        /// Final angle (rad).
        angle: f64,
        /// Rise time (s), > 0.
        rise_time: f64,
        /// Start (s), ≥ 0.
        #[serde(default)]
        t0: f64,
    },
    /// Cubic polynomial rise.
    Cubic {
        /// Final angle (rad).
        angle: f64,
        /// Rise time (s), > 0.
        rise_time: f64,
        /// Start (s), ≥ 0.
        #[serde(default)]
        t0: f64,
    },
    /// Quintic polynomial rise.
    Quintic {
        /// Final angle (rad).
        angle: f64,
        /// Rise time (s), > 0.
        rise_time: f64,
        /// Start (s), ≥ 0.
        #[serde(default)]
        t0: f64,
    },
    /// Piecewise linear (its acceleration is zero between the points).
    Table {
        /// Times (s), strictly increasing.
        t: Vec<f64>,
        /// Angles (rad), the first 0.
        value: Vec<f64>,
        /// Past the last point: hold (default) or continue at the last rate.
        #[serde(default, skip_serializing_if = "After::is_hold")]
        after: After,
    },
    /// C² cubic spline interpolant; build with [`Motion::spline`].
    Spline {
        /// Times (s), strictly increasing, the first 0.
        t: Vec<f64>,
        /// Angles (rad), the first 0.
        value: Vec<f64>,
        /// `φ̇` at `t[0]` (rad/s), clamped start; `None`: natural.
        #[serde(skip_serializing_if = "Option::is_none")]
        rate_start: Option<f64>,
        /// `φ̇` at the last point (rad/s), clamped end; `None`: natural.
        #[serde(skip_serializing_if = "Option::is_none")]
        rate_end: Option<f64>,
        /// Past the last point: hold (default) or continue at the last rate.
        #[serde(default, skip_serializing_if = "After::is_hold")]
        after: After,
        /// `φ̈` at the points (rad/s²), solved from the above by
        /// [`Motion::spline`]; empty when the points are invalid.
        #[serde(skip)]
        curvature: Vec<f64>,
    },
    /// Kane–Ryan–Banerjee spin-up to a constant rate.
    #[serde(rename = "spin_up")]
    SpinUp {
        /// Final rate Ωs (rad/s).
        rate: f64,
        /// Spin-up time Ts (s), > 0.
        rise_time: f64,
        /// Start (s), ≥ 0.
        #[serde(default)]
        t0: f64,
    },
    /// Constant rate from t = 0.
    #[serde(rename = "constant_speed")]
    ConstantSpeed {
        /// Rate (rad/s).
        rate: f64,
    },
}

/// What a table or spline motion does past its last point.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum After {
    /// Holds the last value (`φ̇ = 0`).
    #[default]
    Hold,
    /// Continues at the last rate (`φ̈ = 0`).
    Continue,
}

impl After {
    /// Whether this is the default (omitted when written out, so that
    /// existing scenarios keep their ids).
    pub fn is_hold(&self) -> bool {
        *self == After::Hold
    }
}

/// `φ̈` at the points of the C² cubic spline through `(t, y)`, natural at
/// an end without a rate, clamped at an end with one (the tridiagonal
/// system of the spline's continuity of `φ̇`, solved by the Thomas
/// algorithm); empty unless `t` has ≥ 2 finite, strictly increasing points
/// and `y` as many finite values.
fn spline_curvature(t: &[f64], y: &[f64], r0: Option<f64>, r1: Option<f64>) -> Vec<f64> {
    let n = t.len();
    let valid = n >= 2
        && y.len() == n
        && t.iter().chain(y).all(|x| x.is_finite())
        && t.windows(2).all(|w| w[1] > w[0])
        && r0.is_none_or(f64::is_finite)
        && r1.is_none_or(f64::is_finite);
    if !valid {
        return Vec::new();
    }
    // rows a·M[i−1] + b·M[i] + c·M[i+1] = d
    let (mut a, mut b, mut c, mut d) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let h = |i: usize| t[i + 1] - t[i];
    let slope = |i: usize| (y[i + 1] - y[i]) / h(i);
    match r0 {
        Some(r) => {
            b[0] = h(0) / 3.0;
            c[0] = h(0) / 6.0;
            d[0] = slope(0) - r;
        }
        None => b[0] = 1.0,
    }
    for i in 1..n - 1 {
        a[i] = h(i - 1) / 6.0;
        b[i] = (h(i - 1) + h(i)) / 3.0;
        c[i] = h(i) / 6.0;
        d[i] = slope(i) - slope(i - 1);
    }
    match r1 {
        Some(r) => {
            a[n - 1] = h(n - 2) / 6.0;
            b[n - 1] = h(n - 2) / 3.0;
            d[n - 1] = r - slope(n - 2);
        }
        None => b[n - 1] = 1.0,
    }
    // diagonally dominant: the elimination needs no pivoting
    for i in 1..n {
        let w = a[i] / b[i - 1];
        b[i] -= w * c[i - 1];
        d[i] -= w * d[i - 1];
    }
    let mut m = vec![0.0; n];
    m[n - 1] = d[n - 1] / b[n - 1];
    for i in (0..n - 1).rev() {
        m[i] = (d[i] - c[i] * m[i + 1]) / b[i];
    }
    m
}

impl Motion {
    /// A spline motion through `(t, value)` with its end conditions; its
    /// curvatures are solved here (left empty when the points are invalid,
    /// which validation reports).
    pub fn spline(
        t: Vec<f64>,
        value: Vec<f64>,
        rate_start: Option<f64>,
        rate_end: Option<f64>,
        after: After,
    ) -> Motion {
        let curvature = spline_curvature(&t, &value, rate_start, rate_end);
        Motion::Spline {
            t,
            value,
            rate_start,
            rate_end,
            after,
            curvature,
        }
    }

    /// Times (s) where `φ̈` (parabolic, cubic, spline), `φ̇` (table, and a
    /// spline or table that holds after a nonzero last rate) or `φ⃛`
    /// (spin_up, spline) jumps.
    pub fn jumps(&self) -> Vec<f64> {
        match self {
            Motion::Parabolic { rise_time, t0, .. } => {
                vec![*t0, t0 + 0.5 * rise_time, t0 + rise_time]
            }
            Motion::Cubic { rise_time, t0, .. } => vec![*t0, t0 + rise_time],
            Motion::Quintic { .. } | Motion::ConstantSpeed { .. } => Vec::new(),
            Motion::SpinUp { rise_time, t0, .. } => vec![*t0, t0 + rise_time],
            Motion::Table { t, .. } | Motion::Spline { t, .. } => t.clone(),
        }
    }

    /// `φ̇(0)` (rad/s): the rate a base driven by this motion starts with.
    pub fn initial_rate(&self) -> f64 {
        self.eval(0.0).1
    }

    /// `(φ, φ̇, φ̈)` at time `t` (rad, rad/s, rad/s²).
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let rise = |angle: f64, rt: f64, t0: f64, f: &dyn Fn(f64) -> (f64, f64, f64)| {
            let s = ((t - t0) / rt).clamp(0.0, 1.0);
            let inside = t >= t0 && t < t0 + rt;
            let (p, dp, ddp) = f(s);
            if inside {
                (angle * p, angle * dp / rt, angle * ddp / (rt * rt))
            } else {
                (angle * p, 0.0, 0.0)
            }
        };
        match self {
            Motion::Parabolic {
                angle,
                rise_time,
                t0,
            } => rise(*angle, *rise_time, *t0, &|s| {
                // φ̈ takes its value after the jump at s = ½ (as at the
                // other jumps), where φ and φ̇ of both branches agree
                if s < 0.5 {
                    (2.0 * s * s, 4.0 * s, 4.0)
                } else {
                    (1.0 - 2.0 * (1.0 - s) * (1.0 - s), 4.0 * (1.0 - s), -4.0)
                }
            }),
            Motion::Cubic {
                angle,
                rise_time,
                t0,
            } => rise(*angle, *rise_time, *t0, &|s| {
                (
                    3.0 * s * s - 2.0 * s * s * s,
                    6.0 * s - 6.0 * s * s,
                    6.0 - 12.0 * s,
                )
            }),
            Motion::Quintic {
                angle,
                rise_time,
                t0,
            } => rise(*angle, *rise_time, *t0, &|s| {
                let (s2, s3) = (s * s, s * s * s);
                (
                    10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2,
                    30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2,
                    60.0 * s - 180.0 * s2 + 120.0 * s3,
                )
            }),
            Motion::Table {
                t: ts,
                value,
                after,
            } => {
                let n = ts.len().min(value.len());
                // at rest before the first point; from it (t[0] included,
                // as at every jump) on the next piece
                if n == 0 || t < ts[0] {
                    return (value.first().copied().unwrap_or(0.0), 0.0, 0.0);
                }
                let slope = |k: usize| (value[k] - value[k - 1]) / (ts[k] - ts[k - 1]);
                if t >= ts[n - 1] {
                    return match after {
                        After::Continue if n >= 2 => {
                            let r = slope(n - 1);
                            (value[n - 1] + r * (t - ts[n - 1]), r, 0.0)
                        }
                        _ => (value[n - 1], 0.0, 0.0),
                    };
                }
                let k = ts.partition_point(|&x| x <= t);
                (value[k - 1] + slope(k) * (t - ts[k - 1]), slope(k), 0.0)
            }
            Motion::Spline {
                t: ts,
                value: y,
                after,
                curvature: m,
                ..
            } => {
                let n = m.len();
                if n < 2 || t < ts[0] {
                    return (y.first().copied().unwrap_or(0.0), 0.0, 0.0);
                }
                // on [t_k, t_{k+1}] with a = (t_{k+1} − t)/h, b = 1 − a:
                // φ = a·y_k + b·y_{k+1} + ((a³ − a)·M_k + (b³ − b)·M_{k+1})·h²/6
                let piece = |k: usize, t: f64| {
                    let h = ts[k + 1] - ts[k];
                    let a = (ts[k + 1] - t) / h;
                    let b = (t - ts[k]) / h;
                    (
                        a * y[k]
                            + b * y[k + 1]
                            + ((a * a * a - a) * m[k] + (b * b * b - b) * m[k + 1]) * h * h / 6.0,
                        (y[k + 1] - y[k]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[k]
                            + (3.0 * b * b - 1.0) / 6.0 * h * m[k + 1],
                        a * m[k] + b * m[k + 1],
                    )
                };
                if t >= ts[n - 1] {
                    return match after {
                        After::Continue => {
                            let r = piece(n - 2, ts[n - 1]).1;
                            (y[n - 1] + r * (t - ts[n - 1]), r, 0.0)
                        }
                        After::Hold => (y[n - 1], 0.0, 0.0),
                    };
                }
                let k = ts.partition_point(|&x| x <= t) - 1;
                piece(k, t)
            }
            Motion::SpinUp {
                rate,
                rise_time,
                t0,
            } => {
                let (tau, ts) = (t - t0, *rise_time);
                if tau < 0.0 {
                    (0.0, 0.0, 0.0)
                } else if tau < ts {
                    let w = 2.0 * std::f64::consts::PI / ts;
                    let (sn, cs) = (w * tau).sin_cos();
                    let k = rate / ts;
                    (
                        k * (0.5 * tau * tau + (cs - 1.0) / (w * w)),
                        k * (tau - sn / w),
                        k * (1.0 - cs),
                    )
                } else {
                    (rate * (tau - 0.5 * ts), *rate, 0.0)
                }
            }
            Motion::ConstantSpeed { rate } => (rate * t, *rate, 0.0),
        }
    }
}

/// How the rigid zones at the link ends are modelled (paper section 3).
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Formulation {
    /// The whole link is meshed; the end elements are partly rigid (section 2).
    #[default]
    Proposed,
    /// Only the flexible part is meshed; each rigid zone is a rigid body on
    /// its end node and joints are nonlinear constraints (eq. 16), solved as
    /// an index-1 DAE (Fig. 5b).
    Conventional,
}

impl Formulation {
    /// Whether this is the default (omitted when a scenario is written out,
    /// so that proposed scenarios keep their ids).
    pub fn is_proposed(&self) -> bool {
        *self == Formulation::Proposed
    }
}

/// Run settings.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Simulated time (s), > 0.
    pub end_time: f64,
    /// Fixed step (s), 0 < time_step ≤ end_time.
    pub time_step: f64,
    /// Output sampling interval (s); rounded to a whole number of steps (≥ 1).
    /// Default: end_time / 500.
    #[serde(default)]
    pub sample_interval: Option<f64>,
    /// Blow-up bound as a multiple of the total model length: a run is
    /// "unstable" when a nodal displacement exceeds it. Default 10.
    #[serde(default = "default_blowup")]
    pub blowup_factor: f64,
    /// Linear solver for the reduced mass matrix: "auto" (block tridiagonal),
    /// "block_tridiagonal", "banded" or "dense".
    #[serde(default)]
    pub mass_solver: MassSolverChoice,
    /// Time integrator: "rk4" (the default, the paper's method) or
    /// "generalized_alpha" (implicit, second order; see
    /// [`crate::integrate::GeneralizedAlpha`]).
    #[serde(default, skip_serializing_if = "IntegratorChoice::is_default")]
    pub integrator: IntegratorChoice,
    /// Generalized-α: spectral radius ρ∞ at infinite frequency, in [0, 1]
    /// (1 = no numerical damping). Default 0.9. Unused by RK4.
    #[serde(
        default = "default_spectral_radius",
        skip_serializing_if = "is_default_spectral_radius"
    )]
    pub spectral_radius: f64,
    /// Generalized-α: a step's Newton iteration has converged when the
    /// error it leaves in the accelerations is below this fraction of them
    /// (estimated from the contraction of the corrections; see
    /// [`crate::integrate::newton::Policy`]). Default 1e-6, in (0, 1e-2].
    /// Unused by RK4.
    #[serde(
        default = "default_newton_tolerance",
        skip_serializing_if = "is_default_newton_tolerance"
    )]
    pub newton_tolerance: f64,
    /// Generalized-α: Newton iterations per attempt at a step, 1 to 100
    /// (a step that does not converge is tried once more with a new
    /// iteration matrix, then the run ends as "not converged"). Default 8.
    #[serde(
        default = "default_max_iterations",
        skip_serializing_if = "is_default_max_iterations"
    )]
    pub max_iterations: u32,
}

fn default_blowup() -> f64 {
    10.0
}

// The integrator's fields are written only when they differ from their
// defaults, so that an RK4 scenario serializes (and its case id hashes) as it
// did before they existed.
fn default_spectral_radius() -> f64 {
    0.9
}

fn is_default_spectral_radius(v: &f64) -> bool {
    v.to_bits() == default_spectral_radius().to_bits()
}

fn is_default_newton_tolerance(v: &f64) -> bool {
    v.to_bits() == default_newton_tolerance().to_bits()
}

fn is_default_max_iterations(v: &u32) -> bool {
    *v == default_max_iterations()
}

fn default_newton_tolerance() -> f64 {
    1e-6
}

fn default_max_iterations() -> u32 {
    8
}

/// Choice of time integrator.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorChoice {
    /// Classic fourth-order Runge–Kutta.
    #[default]
    Rk4,
    /// Generalized-α (Chung & Hulbert), solved by modified Newton.
    GeneralizedAlpha,
}

impl IntegratorChoice {
    fn is_default(&self) -> bool {
        *self == IntegratorChoice::default()
    }

    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorChoice::Rk4 => "rk4",
            IntegratorChoice::GeneralizedAlpha => "generalized_alpha",
        }
    }
}

/// Choice of factorization for the reduced mass matrix.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum MassSolverChoice {
    /// Pick by size (see [`crate::linalg`]).
    #[default]
    Auto,
    /// faer dense LLᵀ.
    Dense,
    /// Banded Cholesky with the band found once from the mesh.
    Banded,
    /// Block-tridiagonal LDLᵀ on node blocks.
    #[serde(rename = "block_tridiagonal")]
    BlockTridiagonal,
}

/// Base support of the first link's first node.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Base {
    /// "clamped" (x, y, θ fixed) or "pinned" (x, y fixed, θ free).
    #[serde(default)]
    pub support: Support,
    /// Base point x (m).
    #[serde(default)]
    pub x: f64,
    /// Base point y (m).
    #[serde(default)]
    pub y: f64,
    /// Orientation of the first link at rest (rad).
    #[serde(default)]
    pub angle: f64,
}

impl Default for Base {
    fn default() -> Self {
        Base {
            support: Support::Clamped,
            x: 0.0,
            y: 0.0,
            angle: 0.0,
        }
    }
}

/// Kind of base support.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Support {
    /// Position and orientation fixed.
    #[default]
    Clamped,
    /// Position fixed, orientation free.
    Pinned,
}

/// One flexible link (Table I vocabulary).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Link length `L_bm` (m), > 0.
    pub length: f64,
    /// Axial stiffness EA (N), > 0.
    pub ea: f64,
    /// Bending stiffness EI (N·m²), > 0.
    pub ei: f64,
    /// Mass per unit length ρ (kg/m), > 0.
    pub mass_per_length: f64,
    /// Mass-proportional damping α (1/s), ≥ 0.
    #[serde(default)]
    pub alpha: f64,
    /// Stiffness-proportional damping β (s), ≥ 0.
    #[serde(default)]
    pub beta: f64,
    /// Rigid zone at the link's first node `L_rl` (m), ≥ 0.
    #[serde(default)]
    pub rigid_left: f64,
    /// Rigid zone at the link's last node `L_rr` (m), ≥ 0.
    #[serde(default)]
    pub rigid_right: f64,
    /// Number of elements, ≥ 1.
    pub elements: u32,
    /// How the elements measure their axial strain: `paper` (eq. 6, in node
    /// *i*'s axes; the default) or `chord` (in the chord's axes, with the
    /// bending's shortening; see [`crate::element`]).
    #[serde(default, skip_serializing_if = "AxialStrain::is_paper")]
    pub axial_strain: AxialStrain,
}

/// The element's axial strain measure ([`crate::element`]).
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum AxialStrain {
    /// Eq. (6): the deformation in node *i*'s axes. Under tension a node's
    /// rotation relative to the chord relieves the strain, so a spinning link
    /// stiffens too little, and the error falls only as h².
    #[default]
    Paper,
    /// Co-rotational: the stretch of the chord of the flexible part plus the
    /// shortening of its cubic bending shape, and the end rotations relative
    /// to the chord; the stiffening of the continuum (the consistent
    /// geometric stiffness).
    Chord,
}

impl AxialStrain {
    /// Whether this is the default (omitted when a scenario is written out,
    /// so that scenarios keep their ids).
    pub fn is_paper(&self) -> bool {
        *self == AxialStrain::Paper
    }

    /// The name used in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            AxialStrain::Paper => "paper",
            AxialStrain::Chord => "chord",
        }
    }
}

/// A force and/or moment applied at a node, scaled by a time profile.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Load {
    /// Link number, from 1.
    pub link: u32,
    /// Where on the link: "tip" (its last node), "first" (its first node) or
    /// a node index along the link, 0 = first node.
    #[serde(default)]
    pub at: LoadPoint,
    /// Frame of (fx, fy): "global" or "link" (the loaded node's axes, a follower load).
    #[serde(default)]
    pub frame: Frame,
    /// Force x component (N).
    #[serde(default)]
    pub fx: f64,
    /// Force y component (N).
    #[serde(default)]
    pub fy: f64,
    /// Moment about z (N·m).
    #[serde(default)]
    pub moment: f64,
    /// Time profile multiplying (fx, fy, moment). Default: constant 1.
    #[serde(default)]
    pub profile: Profile,
}

/// Point of a link where a load acts.
#[derive(Clone, Debug, Serialize, PartialEq)]
#[serde(untagged)]
pub enum LoadPoint {
    /// "tip" or "first".
    Named(NamedPoint),
    /// Node index along the link (0 = first node, `elements` = tip).
    Node(u32),
}

impl Default for LoadPoint {
    fn default() -> Self {
        LoadPoint::Named(NamedPoint::Tip)
    }
}

/// Named load points.
#[derive(Clone, Copy, Debug, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum NamedPoint {
    /// The link's last node.
    Tip,
    /// The link's first node.
    First,
}

/// Frame of a load's force components.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Frame {
    /// Global X, Y.
    #[default]
    Global,
    /// Axes of the loaded node (rotate with it).
    Link,
}

/// A scalar time profile `p(t)` (dimensionless multiplier).
#[derive(Clone, Debug, Default, Serialize, PartialEq)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Profile {
    /// `p = 1`.
    #[default]
    Constant,
    /// `p = 0` for t < t0, 1 after.
    Step {
        /// Switch time (s).
        t0: f64,
    },
    /// 0 before t0, linear to 1 at t1, 1 after.
    Ramp {
        /// Start (s).
        t0: f64,
        /// End (s), > t0.
        t1: f64,
    },
    /// Bang-bang pulse: +1 for t0 ≤ t < t1, −1 for t1 ≤ t < t2, 0 otherwise.
    Pulse {
        /// Start (s).
        t0: f64,
        /// Switch (s), > t0.
        t1: f64,
        /// End (s), ≥ t1.
        t2: f64,
    },
    /// `sin(2π·frequency·t + phase)`.
    Sine {
        /// Frequency (Hz).
        frequency: f64,
        /// Phase (rad).
        #[serde(default)]
        phase: f64,
    },
    /// Piecewise-linear through (t, value), held constant outside.
    Table {
        /// Times (s), strictly increasing, at least one.
        t: Vec<f64>,
        /// Values, same length as `t`.
        value: Vec<f64>,
    },
}

impl Profile {
    /// Times (s) where the profile's value jumps.
    pub fn jumps(&self) -> Vec<f64> {
        match self {
            Profile::Step { t0 } => vec![*t0],
            Profile::Pulse { t0, t1, t2 } => vec![*t0, *t1, *t2],
            _ => Vec::new(),
        }
    }

    /// Value at time `t`.
    pub fn eval(&self, t: f64) -> f64 {
        match self {
            Profile::Constant => 1.0,
            Profile::Step { t0 } => {
                if t >= *t0 {
                    1.0
                } else {
                    0.0
                }
            }
            Profile::Ramp { t0, t1 } => ((t - t0) / (t1 - t0)).clamp(0.0, 1.0),
            Profile::Pulse { t0, t1, t2 } => {
                if t >= *t0 && t < *t1 {
                    1.0
                } else if t >= *t1 && t < *t2 {
                    -1.0
                } else {
                    0.0
                }
            }
            Profile::Sine { frequency, phase } => {
                (2.0 * std::f64::consts::PI * frequency * t + phase).sin()
            }
            Profile::Table { t: ts, value } => {
                let n = ts.len();
                if t <= ts[0] {
                    return value[0];
                }
                if t >= ts[n - 1] {
                    return value[n - 1];
                }
                // ts strictly increasing (validated); binary search the interval.
                let k = ts.partition_point(|&x| x <= t);
                let (ta, tb) = (ts[k - 1], ts[k]);
                let (va, vb) = (value[k - 1], value[k]);
                va + (vb - va) * (t - ta) / (tb - ta)
            }
        }
    }
}

/// Initial state.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Initial {
    /// Rigid-body angular velocity about the base point (rad/s); must be 0
    /// with a clamped base. With a base driven by a motion the arm starts
    /// rotating rigidly at the motion's `φ̇(0)`; this field may then be
    /// omitted (or 0) or must equal `φ̇(0)`.
    #[serde(default)]
    pub angular_velocity: f64,
}

impl Scenario {
    /// Parses TOML text. `origin` (a file path) prefixes every message.
    /// Text longer than [`MAX_INPUT_BYTES`] is refused unread; the parser's
    /// messages are cut to a bounded width ([`crate::error::clip_message`]).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        if text.len() as u64 > MAX_INPUT_BYTES {
            return Err(ScenarioError::TooLarge {
                file: origin.to_string(),
                limit: MAX_INPUT_BYTES,
            });
        }
        let sc: Scenario = toml::from_str(text).map_err(|e| ScenarioError::Parse {
            file: origin.to_string(),
            message: crate::error::clip_message(&e.to_string()),
        })?;
        sc.validate(origin)?;
        Ok(sc)
    }

    /// Reads and validates a scenario file (at most [`MAX_INPUT_BYTES`],
    /// UTF-8; see [`read_input`]).
    pub fn from_file(path: &std::path::Path) -> Result<Scenario, ScenarioError> {
        let origin = path.display().to_string();
        let text = read_input(path).map_err(|e| ScenarioError::from_input(&origin, e))?;
        Scenario::from_toml_str(&text, &origin)
    }

    /// Total undeformed length of the chain (m).
    pub fn total_length(&self) -> f64 {
        self.link.iter().map(|l| l.length).sum()
    }

    /// Checks every rule; returns all violations at once.
    pub fn validate(&self, origin: &str) -> Result<(), ScenarioError> {
        let mut v = Vec::new();
        let mut rule = |field: String, r: &str| {
            v.push(Violation {
                field,
                rule: r.to_string(),
            })
        };
        let s = &self.simulation;
        within(
            &mut rule,
            "simulation.end_time",
            s.end_time,
            (MIN_TIME_STEP, MAX_TIME),
            "s",
        );
        within(
            &mut rule,
            "simulation.time_step",
            s.time_step,
            (MIN_TIME_STEP, MAX_TIME),
            "s",
        );
        if s.time_step.is_finite() && s.end_time.is_finite() && s.time_step > s.end_time {
            rule(
                "simulation.time_step".into(),
                "must not exceed simulation.end_time",
            );
        }
        if let Some(si) = s.sample_interval {
            positive(&mut rule, "simulation.sample_interval", si);
        }
        if s.end_time.is_finite()
            && s.time_step.is_finite()
            && s.end_time > 0.0
            && s.time_step > 0.0
        {
            let steps = s.end_time / s.time_step;
            if steps > MAX_STEPS {
                rule(
                    "simulation.time_step".into(),
                    &format!("gives more than {MAX_STEPS:e} steps over end_time"),
                );
            }
            let si = s
                .sample_interval
                .filter(|v| v.is_finite() && *v > 0.0)
                .unwrap_or(s.end_time / 500.0);
            let samples = s.end_time / si.max(s.time_step);
            if samples > MAX_SAMPLES as f64 {
                rule(
                    "simulation.sample_interval".into(),
                    &format!("gives more than {MAX_SAMPLES} output samples over end_time"),
                );
            } else {
                let elements: f64 = self.link.iter().map(|l| l.elements as f64).sum();
                let links = self.link.len() as f64;
                let signals =
                    3.0 * (elements + links) + 5.0 * links + self.actuator.len() as f64 + 8.0;
                if samples * signals > MAX_HISTORY_VALUES {
                    rule(
                        "simulation.sample_interval".into(),
                        &format!(
                            "gives {samples:.0} output samples of about {signals:.0} signals, \
                             more than {MAX_HISTORY_VALUES:e} values in memory: sample less often"
                        ),
                    );
                }
            }
        }
        positive(&mut rule, "simulation.blowup_factor", s.blowup_factor);
        if s.blowup_factor > MAX_BLOWUP_FACTOR && s.blowup_factor.is_finite() {
            rule(
                "simulation.blowup_factor".into(),
                &format!("must be at most {MAX_BLOWUP_FACTOR:e}"),
            );
        }
        if !(0.0..=1.0).contains(&s.spectral_radius) {
            rule(
                "simulation.spectral_radius".into(),
                "must be a number from 0 to 1",
            );
        }
        if !(s.newton_tolerance > 0.0 && s.newton_tolerance <= 1e-2) {
            rule(
                "simulation.newton_tolerance".into(),
                "must be > 0 and at most 1e-2",
            );
        }
        if !(1..=100).contains(&s.max_iterations) {
            rule("simulation.max_iterations".into(), "must be from 1 to 100");
        }
        magnitude(&mut rule, "base.x", self.base.x, MAX_LENGTH, "m");
        magnitude(&mut rule, "base.y", self.base.y, MAX_LENGTH, "m");
        magnitude(&mut rule, "base.angle", self.base.angle, MAX_ANGLE, "rad");
        if self.link.is_empty() {
            rule("link".into(), "at least one [[link]] is required");
        }
        let total: u64 = self.link.iter().map(|l| l.elements as u64).sum();
        if total > MAX_ELEMENTS as u64 && self.link.len() > 1 {
            rule(
                "link".into(),
                &format!(
                    "the links have {total} elements in all; at most {MAX_ELEMENTS} are allowed"
                ),
            );
        }
        if self.link.len() > MAX_LINKS {
            rule(
                "link".into(),
                &format!("at most {MAX_LINKS} [[link]] tables are allowed"),
            );
        }
        let nl = self.link.len() as u32;
        let mut joined = vec![0u32; self.link.len().saturating_sub(1)];
        for (k, j) in self.joint.iter().enumerate() {
            let f = |name: &str| format!("joint[{}].{name}", k + 1);
            let [a, b] = j.between;
            if a == 0 || b == 0 || a > nl || b > nl {
                rule(
                    f("between"),
                    "must name two existing links, numbered from 1",
                );
            } else if b != a + 1 {
                rule(
                    f("between"),
                    "a serial chain joins link k to link k + 1 (e.g. [1, 2])",
                );
            } else {
                joined[a as usize - 1] += 1;
            }
            match j.kind {
                JointKind::Perfect => {
                    if j.radial_stiffness != 0.0 || j.radial_damping != 0.0 {
                        rule(
                            f("kind"),
                            "radial_stiffness and radial_damping belong to a \"flexible\" joint",
                        );
                    }
                }
                JointKind::Flexible => {
                    within(
                        &mut rule,
                        &f("radial_stiffness"),
                        j.radial_stiffness,
                        (MIN_STIFFNESS, MAX_STIFFNESS),
                        "N/m",
                    );
                    within(
                        &mut rule,
                        &f("radial_damping"),
                        j.radial_damping,
                        (0.0, MAX_STIFFNESS),
                        "N·s/m",
                    );
                }
            }
        }
        if !self.joint.is_empty() {
            for (k, &c) in joined.iter().enumerate() {
                if c == 0 {
                    rule(
                        "joint".into(),
                        &format!(
                            "links {} and {} are not joined: the chain is not connected",
                            k + 1,
                            k + 2
                        ),
                    );
                } else if c > 1 {
                    rule(
                        "joint".into(),
                        &format!("links {} and {} are joined more than once", k + 1, k + 2),
                    );
                }
            }
        }
        let mut actuated = std::collections::HashSet::new();
        for (k, a) in self.actuator.iter().enumerate() {
            let f = |name: &str| format!("actuator[{}].{name}", k + 1);
            if a.joint >= nl.max(1) {
                rule(
                    f("joint"),
                    "must be 0 (the base) or a joint between links k and k + 1 (1 ≤ k < number of links)",
                );
            } else if !actuated.insert(a.joint) {
                rule(f("joint"), "another actuator already drives this joint");
            }
            magnitude(&mut rule, &f("torque"), a.torque, MAX_FORCE, "N·m");
            check_profile(&mut rule, &f("profile"), &a.profile);
            match (a.kind, &a.motion) {
                (ActuatorKind::Torque, Some(_)) => {
                    rule(f("motion"), "belongs to a \"motion\" or \"pd\" actuator")
                }
                (ActuatorKind::Motion | ActuatorKind::Pd, None) => rule(
                    f("motion"),
                    "is required by a \"motion\" or \"pd\" actuator",
                ),
                (_, Some(m)) => check_motion(&mut rule, &f("motion"), m),
                _ => {}
            }
            within(&mut rule, &f("kp"), a.kp, (0.0, MAX_STIFFNESS), "N·m/rad");
            within(&mut rule, &f("kd"), a.kd, (0.0, MAX_STIFFNESS), "N·m·s/rad");
            if a.joint == 0 && self.base.support == Support::Clamped {
                rule(
                    f("joint"),
                    "a clamped base cannot be actuated: use support = \"pinned\"",
                );
            }
            // (a PD servo's reference may start moving: the servo lags)
            if let (ActuatorKind::Motion, 1.., Some(m)) = (a.kind, a.joint, &a.motion) {
                let r = m.initial_rate();
                if r != 0.0 {
                    rule(
                        f("motion"),
                        &format!(
                            "a joint's motion must start at rest (φ̇(0) = {r:e} rad/s); \
                             only the base may start moving"
                        ),
                    );
                }
            }
            // a driven base starts at its motion's rate φ̇(0), the arm
            // rotating rigidly with it; a given initial rate must agree
            if let (ActuatorKind::Motion, 0, Some(m)) = (a.kind, a.joint, &a.motion) {
                let (w, r) = (self.initial.angular_velocity, m.initial_rate());
                if w != 0.0 && !((w - r).abs() <= 4.0 * f64::EPSILON * r.abs()) {
                    rule(
                        "initial.angular_velocity".into(),
                        &format!(
                            "must equal the rate the base motion (actuator[{}].motion) starts with, \
                             φ̇(0) = {r:e} rad/s, or be omitted (got {w:e} rad/s)",
                            k + 1
                        ),
                    );
                }
            }
        }
        for (k, l) in self.link.iter().enumerate() {
            let f = |name: &str| format!("link[{}].{name}", k + 1);
            within(
                &mut rule,
                &f("length"),
                l.length,
                (MIN_LENGTH, MAX_LENGTH),
                "m",
            );
            within(
                &mut rule,
                &f("ea"),
                l.ea,
                (MIN_STIFFNESS, MAX_STIFFNESS),
                "N",
            );
            within(
                &mut rule,
                &f("ei"),
                l.ei,
                (MIN_STIFFNESS, MAX_STIFFNESS),
                "N·m²",
            );
            within(
                &mut rule,
                &f("mass_per_length"),
                l.mass_per_length,
                (MIN_MASS_PER_LENGTH, MAX_MASS_PER_LENGTH),
                "kg/m",
            );
            within(&mut rule, &f("alpha"), l.alpha, (0.0, MAX_ALPHA), "1/s");
            within(&mut rule, &f("beta"), l.beta, (0.0, MAX_BETA), "s");
            within(
                &mut rule,
                &f("rigid_left"),
                l.rigid_left,
                (0.0, MAX_LENGTH),
                "m",
            );
            within(
                &mut rule,
                &f("rigid_right"),
                l.rigid_right,
                (0.0, MAX_LENGTH),
                "m",
            );
            if l.elements == 0 {
                rule(f("elements"), "must be at least 1");
            } else if l.elements > MAX_ELEMENTS_PER_LINK {
                rule(
                    f("elements"),
                    &format!("must be at most {MAX_ELEMENTS_PER_LINK}"),
                );
            } else if self.formulation == Formulation::Conventional {
                // only the flexible part is meshed
                if l.length > 0.0 && !(l.length - l.rigid_left - l.rigid_right > 1e-9 * l.length) {
                    rule(
                        f("rigid_right"),
                        "rigid zones must leave a flexible part (rigid_left + rigid_right < length)",
                    );
                }
            } else if l.length > 0.0 && l.rigid_left >= 0.0 && l.rigid_right >= 0.0 {
                let le = l.length / l.elements as f64;
                let (first, last) = if l.elements == 1 {
                    (
                        le - l.rigid_left - l.rigid_right,
                        le - l.rigid_left - l.rigid_right,
                    )
                } else {
                    (le - l.rigid_left, le - l.rigid_right)
                };
                if !(first > 1e-9 * le) {
                    rule(
                        f("rigid_left"),
                        "rigid zones must leave a flexible part in the first element \
                         (rigid_left [+ rigid_right if one element] < length / elements)",
                    );
                }
                if l.elements > 1 && !(last > 1e-9 * le) {
                    rule(
                        f("rigid_right"),
                        "rigid zone must leave a flexible part in the last element (rigid_right < length / elements)",
                    );
                }
            }
        }
        for (k, ld) in self.load.iter().enumerate() {
            let f = |name: &str| format!("load[{}].{name}", k + 1);
            if ld.link == 0 || ld.link as usize > self.link.len() {
                rule(f("link"), "must name an existing link, numbered from 1");
            } else if let LoadPoint::Node(n) = ld.at {
                let l = &self.link[ld.link as usize - 1];
                if n > l.elements {
                    rule(
                        f("at"),
                        "node index must be between 0 and the link's element count",
                    );
                } else if self.formulation == Formulation::Conventional
                    && (l.rigid_left > 0.0 || l.rigid_right > 0.0)
                {
                    // node k is at k·L/n in one mesh and L_rl + k·L_f/n in the
                    // other: the same file would load different points
                    rule(
                        f("at"),
                        "a node index names different points in the two formulations when the \
                         link has rigid zones; with formulation = \"conventional\" use \"tip\" or \"first\"",
                    );
                }
            }
            magnitude(&mut rule, &f("fx"), ld.fx, MAX_FORCE, "N");
            magnitude(&mut rule, &f("fy"), ld.fy, MAX_FORCE, "N");
            magnitude(&mut rule, &f("moment"), ld.moment, MAX_FORCE, "N·m");
            check_profile(&mut rule, &f("profile"), &ld.profile);
        }
        magnitude(
            &mut rule,
            "initial.angular_velocity",
            self.initial.angular_velocity,
            MAX_ANGULAR_VELOCITY,
            "rad/s",
        );
        if self.base.support == Support::Clamped && self.initial.angular_velocity != 0.0 {
            rule(
                "initial.angular_velocity".into(),
                "must be 0 with a clamped base",
            );
        }
        if v.is_empty() {
            Ok(())
        } else {
            Err(ScenarioError::Invalid {
                file: origin.to_string(),
                violations: v,
            })
        }
    }
}

fn check_profile(rule: &mut impl FnMut(String, &str), field: &str, p: &Profile) {
    let f = |name: &str| format!("{field}.{name}");
    match p {
        Profile::Constant => {}
        Profile::Step { t0 } => magnitude(rule, &f("t0"), *t0, MAX_TIME, "s"),
        Profile::Ramp { t0, t1 } => {
            magnitude(rule, &f("t0"), *t0, MAX_TIME, "s");
            magnitude(rule, &f("t1"), *t1, MAX_TIME, "s");
            if t1 <= t0 {
                rule(f("t1"), "must be greater than t0");
            }
        }
        Profile::Pulse { t0, t1, t2 } => {
            for (n, v) in [("t0", t0), ("t1", t1), ("t2", t2)] {
                magnitude(rule, &f(n), *v, MAX_TIME, "s");
            }
            if !(t1 > t0) {
                rule(f("t1"), "must be greater than t0");
            }
            if !(t2 >= t1) {
                rule(f("t2"), "must not be less than t1");
            }
        }
        Profile::Sine { frequency, phase } => {
            magnitude(rule, &f("frequency"), *frequency, MAX_FREQUENCY, "Hz");
            magnitude(rule, &f("phase"), *phase, MAX_ANGLE, "rad");
        }
        Profile::Table { t, value } => {
            if t.is_empty() {
                rule(f("t"), "needs at least one point");
            }
            if t.len() != value.len() {
                rule(f("value"), "must have as many entries as t");
            }
            if t.iter().chain(value).any(|x| !x.is_finite()) {
                rule(field.to_string(), "table entries must be finite numbers");
            } else if t.iter().any(|x| x.abs() > MAX_TIME) {
                rule(
                    f("t"),
                    &format!("times must be from -{MAX_TIME:e} to {MAX_TIME:e} s"),
                );
            } else if value.iter().any(|x| x.abs() > MAX_FORCE) {
                rule(
                    f("value"),
                    &format!("values must be from -{MAX_FORCE:e} to {MAX_FORCE:e}"),
                );
            }
            if t.windows(2).any(|w| !(w[1] > w[0])) {
                rule(f("t"), "times must be strictly increasing");
            }
        }
    }
}

fn check_motion(rule: &mut impl FnMut(String, &str), field: &str, m: &Motion) {
    let f = |name: &str| format!("{field}.{name}");
    match m {
        Motion::Parabolic {
            angle,
            rise_time,
            t0,
        }
        | Motion::Cubic {
            angle,
            rise_time,
            t0,
        }
        | Motion::Quintic {
            angle,
            rise_time,
            t0,
        } => {
            magnitude(rule, &f("angle"), *angle, MAX_ANGLE, "rad");
            within(
                rule,
                &f("rise_time"),
                *rise_time,
                (MIN_TIME_STEP, MAX_TIME),
                "s",
            );
            within(rule, &f("t0"), *t0, (0.0, MAX_TIME), "s");
        }
        Motion::SpinUp {
            rate,
            rise_time,
            t0,
        } => {
            magnitude(rule, &f("rate"), *rate, MAX_ANGULAR_VELOCITY, "rad/s");
            within(
                rule,
                &f("rise_time"),
                *rise_time,
                (MIN_TIME_STEP, MAX_TIME),
                "s",
            );
            within(rule, &f("t0"), *t0, (0.0, MAX_TIME), "s");
        }
        Motion::ConstantSpeed { rate } => {
            magnitude(rule, &f("rate"), *rate, MAX_ANGULAR_VELOCITY, "rad/s");
        }
        Motion::Spline {
            t,
            value,
            rate_start,
            rate_end,
            ..
        } => {
            check_motion(
                rule,
                field,
                &Motion::Table {
                    t: t.clone(),
                    value: value.clone(),
                    after: After::Hold,
                },
            );
            if t.len() == 1 {
                rule(f("t"), "a spline needs at least two points");
            }
            if t.first().is_some_and(|t0| *t0 != 0.0) {
                rule(f("t"), "a spline must start at t = 0 s");
            }
            for (name, r) in [("rate_start", rate_start), ("rate_end", rate_end)] {
                if let Some(r) = r {
                    magnitude(rule, &f(name), *r, MAX_ANGULAR_VELOCITY, "rad/s");
                }
            }
        }
        Motion::Table { t, value, .. } => {
            check_profile(
                rule,
                field,
                &Profile::Table {
                    t: t.clone(),
                    value: value.clone(),
                },
            );
            if value.iter().any(|v| v.abs() > MAX_ANGLE) {
                rule(
                    f("value"),
                    &format!("angles must be from -{MAX_ANGLE:e} to {MAX_ANGLE:e} rad"),
                );
            }
            if t.windows(2).any(|w| w[1] - w[0] < MIN_TIME_STEP)
                && t.windows(2).all(|w| w[1] > w[0])
            {
                rule(
                    f("t"),
                    &format!("times must be at least {MIN_TIME_STEP:e} s apart"),
                );
            }
            if value.first().is_some_and(|v| *v != 0.0) {
                rule(f("value"), "must start at 0 rad (the links start straight)");
            }
        }
    }
}

/// `x` finite and in `[lo, hi]` (`unit` names the unit in the message):
/// "must be > 0" when `lo > 0` and `x ≤ 0`, "must be ≥ 0" when `lo = 0` and
/// `x < 0`, else "must be from lo to hi unit".
fn within(
    rule: &mut impl FnMut(String, &str),
    field: &str,
    x: f64,
    (lo, hi): (f64, f64),
    unit: &str,
) {
    if !x.is_finite() {
        rule(
            field.to_string(),
            "must be a finite number (not NaN or infinite)",
        );
    } else if lo > 0.0 && x <= 0.0 {
        rule(field.to_string(), "must be > 0");
    } else if x < 0.0 && lo == 0.0 {
        rule(field.to_string(), "must be ≥ 0");
    } else if x < lo || x > hi {
        let lo = if lo == 0.0 {
            "0".to_string()
        } else {
            format!("{lo:e}")
        };
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" {unit}")
        };
        rule(
            field.to_string(),
            &format!("must be from {lo} to {hi:e}{unit}"),
        );
    }
}

/// `x` finite with `|x| ≤ max`.
fn magnitude(rule: &mut impl FnMut(String, &str), field: &str, x: f64, max: f64, unit: &str) {
    if !x.is_finite() {
        rule(
            field.to_string(),
            "must be a finite number (not NaN or infinite)",
        );
    } else if x.abs() > max {
        rule(
            field.to_string(),
            &format!("must be from -{max:e} to {max:e} {unit}"),
        );
    }
}

fn positive(rule: &mut impl FnMut(String, &str), field: &str, x: f64) {
    if !x.is_finite() {
        rule(
            field.to_string(),
            "must be a finite number (not NaN or infinite)",
        );
    } else if x <= 0.0 {
        rule(field.to_string(), "must be > 0");
    }
}
