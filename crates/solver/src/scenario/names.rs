//! Reading the enum-like fields of a scenario (`base.support`,
//! `simulation.integrator`, `load.at`, a profile's `kind`, …): a bad value
//! is refused with the field's name and every valid value, e.g.
//! `base.support: must be one of "clamped", "pinned" (got "fixed")`,
//! instead of serde's wording about variants of internal types.
//!
//! Only deserialization is written here; every type keeps its derived
//! `Serialize`, so scenarios serialize (and case ids hash) as before.

use super::{
    ActuatorKind, After, AxialStrain, Formulation, Frame, IntegratorChoice, JointKind, LoadPoint,
    MassSolverChoice, Motion, NamedPoint, Profile, Support,
};
use serde::de::{self, Deserializer, Visitor};
use serde::Deserialize;
use std::fmt;

/// Every enum-like field of a scenario and its valid values, as the
/// messages name them (a profile's `kind` is the same in loads and
/// actuators), each also a grid parameter's range; a motion's `after`
/// ("hold", "continue") is read the same way but is not a grid parameter.
pub const NAMED_FIELDS: &[(&str, &[&str])] = &[
    ("formulation", FORMULATION),
    ("base.support", SUPPORT),
    ("link.axial_strain", AXIAL_STRAIN),
    ("simulation.integrator", INTEGRATOR),
    ("simulation.mass_solver", MASS_SOLVER),
    ("joint.kind", JOINT_KIND),
    ("actuator.kind", ACTUATOR_KIND),
    ("actuator.motion.kind", MOTION_KIND),
    ("load.at", NAMED_POINT),
    ("load.frame", FRAME),
    ("profile.kind", PROFILE_KIND),
];

const FORMULATION: &[&str] = &["proposed", "conventional"];
const SUPPORT: &[&str] = &["clamped", "pinned"];
const AXIAL_STRAIN: &[&str] = &["paper", "chord"];
const INTEGRATOR: &[&str] = &["rk4", "generalized_alpha"];
const MASS_SOLVER: &[&str] = &["auto", "block_tridiagonal", "banded", "dense"];
const JOINT_KIND: &[&str] = &["perfect", "flexible"];
const ACTUATOR_KIND: &[&str] = &["torque", "motion", "pd"];
const MOTION_KIND: &[&str] = &[
    "parabolic",
    "cubic",
    "quintic",
    "table",
    "spline",
    "spin_up",
    "constant_speed",
];
const AFTER: &[&str] = &["hold", "continue"];
const NAMED_POINT: &[&str] = &["tip", "first"];
const FRAME: &[&str] = &["global", "link"];
const PROFILE_KIND: &[&str] = &["constant", "step", "ramp", "pulse", "sine", "table"];

/// Longest excerpt of a refused value quoted in a message (characters).
const MAX_QUOTED: usize = 60;

fn quoted(s: &str) -> String {
    let mut q: String = s.chars().take(MAX_QUOTED).collect();
    if s.chars().nth(MAX_QUOTED).is_some() {
        q.push('…');
    }
    format!("\"{}\"", q.escape_debug())
}

fn list(valid: &[&str]) -> String {
    valid
        .iter()
        .map(|v| format!("\"{v}\""))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Reads a string naming one of `valid`; anything else is refused with the
/// field, the valid values and the value given.
struct Name {
    field: &'static str,
    valid: &'static [&'static str],
    /// Also accept a node index (`load.at`).
    index: bool,
}

/// What a [`Name`] read.
enum Got {
    Name(usize),
    Index(u32),
}

impl Name {
    fn expected(&self) -> String {
        if self.index {
            format!(
                "{} or a node index (an integer from 0 to the link's element count)",
                list(self.valid)
            )
        } else {
            list(self.valid)
        }
    }

    fn refuse<E: de::Error>(&self, got: &str) -> E {
        E::custom(format!(
            "{}: must be one of {} (got {got})",
            self.field,
            self.expected()
        ))
    }
}

impl<'de> Visitor<'de> for &Name {
    type Value = Got;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}: one of {}", self.field, self.expected())
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<Got, E> {
        match self.valid.iter().position(|n| *n == v) {
            Some(i) => Ok(Got::Name(i)),
            None => Err(self.refuse(&quoted(v))),
        }
    }

    fn visit_i64<E: de::Error>(self, v: i64) -> Result<Got, E> {
        match u32::try_from(v) {
            Ok(k) if self.index => Ok(Got::Index(k)),
            _ => Err(self.refuse(&v.to_string())),
        }
    }

    fn visit_u64<E: de::Error>(self, v: u64) -> Result<Got, E> {
        match u32::try_from(v) {
            Ok(k) if self.index => Ok(Got::Index(k)),
            _ => Err(self.refuse(&v.to_string())),
        }
    }

    fn visit_f64<E: de::Error>(self, v: f64) -> Result<Got, E> {
        Err(self.refuse(&v.to_string()))
    }

    fn visit_bool<E: de::Error>(self, v: bool) -> Result<Got, E> {
        Err(self.refuse(&v.to_string()))
    }
}

fn read<'de, D: Deserializer<'de>>(
    d: D,
    field: &'static str,
    valid: &'static [&'static str],
    index: bool,
) -> Result<Got, D::Error> {
    d.deserialize_any(&Name {
        field,
        valid,
        index,
    })
}

macro_rules! named {
    ($ty:ident, $field:literal, $valid:ident, [$($var:expr),+ $(,)?]) => {
        impl<'de> Deserialize<'de> for $ty {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                const ALL: &[$ty] = &[$($var),+];
                match read(d, $field, $valid, false)? {
                    Got::Name(i) => Ok(ALL[i]),
                    Got::Index(_) => unreachable!("no index accepted"),
                }
            }
        }
    };
}

named!(
    Formulation,
    "formulation",
    FORMULATION,
    [Formulation::Proposed, Formulation::Conventional]
);
named!(
    Support,
    "base.support",
    SUPPORT,
    [Support::Clamped, Support::Pinned]
);
named!(
    AxialStrain,
    "link.axial_strain",
    AXIAL_STRAIN,
    [AxialStrain::Paper, AxialStrain::Chord]
);
named!(
    IntegratorChoice,
    "simulation.integrator",
    INTEGRATOR,
    [IntegratorChoice::Rk4, IntegratorChoice::GeneralizedAlpha]
);
named!(
    MassSolverChoice,
    "simulation.mass_solver",
    MASS_SOLVER,
    [
        MassSolverChoice::Auto,
        MassSolverChoice::BlockTridiagonal,
        MassSolverChoice::Banded,
        MassSolverChoice::Dense
    ]
);
named!(
    JointKind,
    "joint.kind",
    JOINT_KIND,
    [JointKind::Perfect, JointKind::Flexible]
);
named!(
    ActuatorKind,
    "actuator.kind",
    ACTUATOR_KIND,
    [ActuatorKind::Torque, ActuatorKind::Motion, ActuatorKind::Pd]
);
named!(
    NamedPoint,
    "load.at",
    NAMED_POINT,
    [NamedPoint::Tip, NamedPoint::First]
);
named!(Frame, "load.frame", FRAME, [Frame::Global, Frame::Link]);
named!(
    After,
    "actuator.motion.after",
    AFTER,
    [After::Hold, After::Continue]
);

impl<'de> Deserialize<'de> for LoadPoint {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match read(d, "load.at", NAMED_POINT, true)? {
            Got::Name(0) => LoadPoint::Named(NamedPoint::Tip),
            Got::Name(_) => LoadPoint::Named(NamedPoint::First),
            Got::Index(k) => LoadPoint::Node(k),
        })
    }
}

/// A kind name of a profile or motion table.
struct Kind(usize);

fn kind<'de, D: Deserializer<'de>>(
    d: D,
    field: &'static str,
    valid: &'static [&'static str],
) -> Result<Kind, D::Error> {
    match read(d, field, valid, false)? {
        Got::Name(i) => Ok(Kind(i)),
        Got::Index(_) => unreachable!("no index accepted"),
    }
}

struct ProfileKind(Kind);

impl<'de> Deserialize<'de> for ProfileKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        kind(d, "profile.kind", PROFILE_KIND).map(ProfileKind)
    }
}

struct MotionKind(Kind);

impl<'de> Deserialize<'de> for MotionKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        kind(d, "actuator.motion.kind", MOTION_KIND).map(MotionKind)
    }
}

/// Every field any profile kind has; which belong to which kind is checked
/// after reading.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProfileFields {
    kind: ProfileKind,
    t0: Option<f64>,
    t1: Option<f64>,
    t2: Option<f64>,
    frequency: Option<f64>,
    phase: Option<f64>,
    t: Option<Vec<f64>>,
    value: Option<Vec<f64>>,
}

/// Every field any motion kind has.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MotionFields {
    kind: MotionKind,
    angle: Option<f64>,
    rise_time: Option<f64>,
    t0: Option<f64>,
    t: Option<Vec<f64>>,
    value: Option<Vec<f64>>,
    rate: Option<f64>,
    rate_start: Option<f64>,
    rate_end: Option<f64>,
    after: Option<After>,
}

/// `e` with the internal type `name` replaced by what the user writes.
fn rename_struct<E: serde::de::Error>(e: E, name: &str, shown: &str) -> E {
    E::custom(e.to_string().replace(&format!("struct {name}"), shown))
}

/// Checks that kind `name` of `what` got exactly its fields: each of
/// `given` (name, present) is either in `takes` or absent, and each of
/// `required` is present.
fn fields_of(
    what: &str,
    name: &str,
    given: &[(&str, bool)],
    takes: &[&str],
    required: &[&str],
) -> Result<(), String> {
    let takes_text = if takes.is_empty() {
        "no other field".to_string()
    } else {
        takes.join(", ")
    };
    for (f, present) in given {
        if *present && !takes.contains(f) {
            return Err(format!(
                "{what}: field `{f}` does not belong to kind \"{name}\" (it takes {takes_text})"
            ));
        }
    }
    for f in required {
        if !given.iter().any(|(g, p)| g == f && *p) {
            return Err(format!(
                "{what}: kind \"{name}\" requires `{f}` (it takes {takes_text})"
            ));
        }
    }
    Ok(())
}

impl<'de> Deserialize<'de> for Profile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let p = ProfileFields::deserialize(d).map_err(|e| {
            rename_struct(
                e,
                "ProfileFields",
                "a profile table such as { kind = \"step\", t0 = 0.0 }",
            )
        })?;
        let name = PROFILE_KIND[p.kind.0 .0];
        let given = [
            ("t0", p.t0.is_some()),
            ("t1", p.t1.is_some()),
            ("t2", p.t2.is_some()),
            ("frequency", p.frequency.is_some()),
            ("phase", p.phase.is_some()),
            ("t", p.t.is_some()),
            ("value", p.value.is_some()),
        ];
        let (takes, required): (&[&str], &[&str]) = match name {
            "constant" => (&[], &[]),
            "step" => (&["t0"], &["t0"]),
            "ramp" => (&["t0", "t1"], &["t0", "t1"]),
            "pulse" => (&["t0", "t1", "t2"], &["t0", "t1", "t2"]),
            "sine" => (&["frequency", "phase"], &["frequency"]),
            _ => (&["t", "value"], &["t", "value"]),
        };
        fields_of("profile", name, &given, takes, required).map_err(de::Error::custom)?;
        let v = |x: Option<f64>| x.unwrap_or(0.0);
        Ok(match name {
            "constant" => Profile::Constant,
            "step" => Profile::Step { t0: v(p.t0) },
            "ramp" => Profile::Ramp {
                t0: v(p.t0),
                t1: v(p.t1),
            },
            "pulse" => Profile::Pulse {
                t0: v(p.t0),
                t1: v(p.t1),
                t2: v(p.t2),
            },
            "sine" => Profile::Sine {
                frequency: v(p.frequency),
                phase: v(p.phase),
            },
            _ => Profile::Table {
                t: p.t.unwrap_or_default(),
                value: p.value.unwrap_or_default(),
            },
        })
    }
}

impl<'de> Deserialize<'de> for Motion {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let m = MotionFields::deserialize(d).map_err(|e| {
            rename_struct(
                e,
                "MotionFields",
                "a motion table such as { kind = \"quintic\", angle = 0.5, rise_time = 1.0 }",
            )
        })?;
        let name = MOTION_KIND[m.kind.0 .0];
        let given = [
            ("angle", m.angle.is_some()),
            ("rise_time", m.rise_time.is_some()),
            ("t0", m.t0.is_some()),
            ("t", m.t.is_some()),
            ("value", m.value.is_some()),
            ("rate", m.rate.is_some()),
            ("rate_start", m.rate_start.is_some()),
            ("rate_end", m.rate_end.is_some()),
            ("after", m.after.is_some()),
        ];
        let (takes, required): (&[&str], &[&str]) = match name {
            "table" => (&["t", "value", "after"], &["t", "value"]),
            "spline" => (
                &["t", "value", "rate_start", "rate_end", "after"],
                &["t", "value"],
            ),
            "spin_up" => (&["rate", "rise_time", "t0"], &["rate", "rise_time"]),
            "constant_speed" => (&["rate"], &["rate"]),
            _ => (&["angle", "rise_time", "t0"], &["angle", "rise_time"]),
        };
        fields_of("actuator.motion", name, &given, takes, required).map_err(de::Error::custom)?;
        let (angle, rise_time, t0) = (
            m.angle.unwrap_or(0.0),
            m.rise_time.unwrap_or(0.0),
            m.t0.unwrap_or(0.0),
        );
        Ok(match name {
            "parabolic" => Motion::Parabolic {
                angle,
                rise_time,
                t0,
            },
            "cubic" => Motion::Cubic {
                angle,
                rise_time,
                t0,
            },
            "quintic" => Motion::Quintic {
                angle,
                rise_time,
                t0,
            },
            "table" => Motion::Table {
                t: m.t.unwrap_or_default(),
                value: m.value.unwrap_or_default(),
                after: m.after.unwrap_or_default(),
            },
            "spline" => Motion::spline(
                m.t.unwrap_or_default(),
                m.value.unwrap_or_default(),
                m.rate_start,
                m.rate_end,
                m.after.unwrap_or_default(),
            ),
            "spin_up" => Motion::SpinUp {
                rate: m.rate.unwrap_or(0.0),
                rise_time,
                t0,
            },
            _ => Motion::ConstantSpeed {
                rate: m.rate.unwrap_or(0.0),
            },
        })
    }
}
