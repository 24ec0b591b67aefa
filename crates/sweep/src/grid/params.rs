//! Grid parameters: names that address fields of a scenario, and how a value
//! is applied to the scenario's TOML tree.
//!
//! A parameter is either a shortcut or a dotted path:
//!
//! | name | sets |
//! |---|---|
//! | `rigid_ratio` | `rigid_left = rigid_right = value × length` on every link (fraction of link length) |
//! | `elements_per_link` | `elements` on every link |
//! | `ea`, `ei`, `mass_per_length`, `alpha`, `beta`, `length`, `rigid_left`, `rigid_right`, `elements`, `axial_strain` | that field on every link |
//! | `time_step`, `end_time`, `sample_interval`, `blowup_factor`, `mass_solver`, `integrator`, `spectral_radius`, `newton_tolerance`, `max_iterations` | `simulation.<name>` |
//! | `support` | `base.support` |
//! | `formulation` | the scenario's `formulation` (`"proposed"` or `"conventional"`) |
//! | `section.field` | a field of a section (`simulation.time_step`, `base.x`, `initial.angular_velocity`) |
//! | `link.field` | that field on every link |
//! | `linkK.field`, `loadK.field[.sub]`, `jointK.field`, `actuatorK.field[.sub]` | the K-th (from 1) `[[link]]`, `[[load]]`, `[[joint]]` or `[[actuator]]`, e.g. `load1.fy`, `load1.profile.t0`, `actuator1.torque`, `actuator2.motion.rise_time`, `joint1.radial_stiffness` |

use toml::Value;

/// Shortcuts that set one field on every link.
pub const LINK_FIELDS: &[&str] = &[
    "ea",
    "ei",
    "mass_per_length",
    "alpha",
    "beta",
    "length",
    "rigid_left",
    "rigid_right",
    "elements",
    "axial_strain",
];
/// Shortcuts for `simulation.<name>`.
pub const SIMULATION_FIELDS: &[&str] = &[
    "time_step",
    "end_time",
    "sample_interval",
    "blowup_factor",
    "mass_solver",
    "integrator",
    "spectral_radius",
    "newton_tolerance",
    "max_iterations",
];

/// Why a parameter could not be applied.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ParamError {
    /// The name addresses nothing in a scenario.
    #[error("unknown parameter `{0}`")]
    Unknown(String),
    /// The value has the wrong kind for the parameter.
    #[error("{0}")]
    BadValue(String),
}

/// Applies `name = value` to the scenario tree `sc` (a TOML table).
pub fn apply(sc: &mut Value, name: &str, value: &Value) -> Result<(), ParamError> {
    let unknown = || ParamError::Unknown(name.to_string());
    match name {
        "rigid_ratio" => {
            let r = value
                .as_float()
                .or_else(|| value.as_integer().map(|i| i as f64))
                .ok_or_else(|| {
                    ParamError::BadValue(
                        "rigid_ratio must be a number (fraction of link length)".into(),
                    )
                })?;
            for link in links_mut(sc)? {
                let len = link.get("length").and_then(num).ok_or_else(unknown)?;
                let t = link.as_table_mut().ok_or_else(unknown)?;
                t.insert("rigid_left".into(), Value::Float(r * len));
                t.insert("rigid_right".into(), Value::Float(r * len));
            }
            Ok(())
        }
        "elements_per_link" => set_all_links(sc, "elements", value),
        "support" => set_path(sc, &["base", "support"], value),
        "formulation" => set_path(sc, &["formulation"], value),
        n if LINK_FIELDS.contains(&n) => set_all_links(sc, n, value),
        n if SIMULATION_FIELDS.contains(&n) => set_path(sc, &["simulation", n], value),
        _ => {
            let parts: Vec<&str> = name.split('.').collect();
            if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
                return Err(unknown());
            }
            let head = parts[0];
            if head == "link" {
                return set_all_links_path(sc, &parts[1..], value);
            }
            for (prefix, key) in [
                ("link", "link"),
                ("load", "load"),
                ("joint", "joint"),
                ("actuator", "actuator"),
            ] {
                if let Some(k) = head
                    .strip_prefix(prefix)
                    .and_then(|k| k.parse::<usize>().ok())
                {
                    let arr = sc
                        .get_mut(key)
                        .and_then(|v| v.as_array_mut())
                        .ok_or_else(unknown)?;
                    if k == 0 || k > arr.len() {
                        return Err(unknown());
                    }
                    return set_path(&mut arr[k - 1], &parts[1..], value);
                }
            }
            if ["simulation", "base", "initial"].contains(&head) {
                return set_path(sc, &parts, value);
            }
            Err(unknown())
        }
    }
}

fn num(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

fn links_mut(sc: &mut Value) -> Result<&mut Vec<Value>, ParamError> {
    sc.get_mut("link")
        .and_then(|v| v.as_array_mut())
        .ok_or_else(|| ParamError::Unknown("link".into()))
}

fn set_all_links(sc: &mut Value, field: &str, value: &Value) -> Result<(), ParamError> {
    set_all_links_path(sc, &[field], value)
}

fn set_all_links_path(sc: &mut Value, path: &[&str], value: &Value) -> Result<(), ParamError> {
    for link in links_mut(sc)? {
        set_path(link, path, value)?;
    }
    Ok(())
}

/// Sets a nested key, creating intermediate tables; the scenario's own
/// deserialization (deny_unknown_fields) then refuses names that do not exist.
fn set_path(v: &mut Value, path: &[&str], value: &Value) -> Result<(), ParamError> {
    let mut cur = v;
    for (i, key) in path.iter().enumerate() {
        let t = cur
            .as_table_mut()
            .ok_or_else(|| ParamError::Unknown(path.join(".")))?;
        if i + 1 == path.len() {
            t.insert(key.to_string(), value.clone());
            return Ok(());
        }
        cur = t
            .entry(key.to_string())
            .or_insert_with(|| Value::Table(Default::default()));
    }
    Ok(())
}

/// Kind of a parameter's value, as written in a grid file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A number (an integer is accepted too).
    Float,
    /// A whole number.
    Integer,
    /// A string.
    Text,
    /// `true` or `false`.
    Bool,
}

impl Kind {
    /// `float`, `integer`, `text` or `bool`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Float => "float",
            Kind::Integer => "integer",
            Kind::Text => "text",
            Kind::Bool => "bool",
        }
    }
}

/// The values a parameter may take (the scenario's own checks, see
/// `flexlink_solver::scenario`, are the authority; this describes them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// `lo ≤ v ≤ hi` (`lo < v` when `lo_open`).
    Interval {
        /// Lower bound.
        lo: f64,
        /// Upper bound (inclusive).
        hi: f64,
        /// Whether `lo` itself is refused.
        lo_open: bool,
    },
    /// `|v| ≤` the bound.
    Magnitude(f64),
    /// A whole number from `.0` to `.1`.
    Integers(i64, i64),
    /// One of the values `flexlink_solver::scenario::NAMED_FIELDS` lists
    /// under this key.
    Named(&'static str),
    /// Described in words.
    Rule(&'static str),
}

impl Range {
    /// The valid values as text, e.g. `1e-6 to 1e4`, `|v| ≤ 1e12`,
    /// `"clamped", "pinned"`.
    pub fn describe(&self) -> String {
        match *self {
            Range::Interval { lo, hi, lo_open } => match (lo_open, hi.is_finite()) {
                (true, true) => format!("> {} and ≤ {}", number(lo), number(hi)),
                (true, false) => format!("> {}", number(lo)),
                (false, true) => format!("{} to {}", number(lo), number(hi)),
                (false, false) => format!("≥ {}", number(lo)),
            },
            Range::Magnitude(m) => format!("|v| ≤ {}", number(m)),
            Range::Integers(a, b) => format!("{a} to {b}"),
            Range::Named(_) => self
                .values()
                .iter()
                .map(|v| format!("\"{v}\""))
                .collect::<Vec<_>>()
                .join(", "),
            Range::Rule(r) => r.to_string(),
        }
    }

    /// The valid values of a [`Range::Named`] parameter (empty otherwise).
    pub fn values(&self) -> &'static [&'static str] {
        match *self {
            Range::Named(key) => flexlink_solver::scenario::NAMED_FIELDS
                .iter()
                .find(|(k, _)| *k == key)
                .map_or(&[], |(_, v)| *v),
            _ => &[],
        }
    }
}

/// A bound as written in a grid file: `0`, `1`, `0.5`, `1e-6`, `1e15`.
fn number(x: f64) -> String {
    let plain = format!("{x}");
    let sci = format!("{x:e}");
    if plain.len() <= sci.len() {
        plain
    } else {
        sci
    }
}

/// One grid parameter: its name, type, unit, valid values and meaning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParamDecl {
    /// The name in a grid file; `K` stands for an index from 1 (`loadK.fy`
    /// is written `load1.fy`, `load2.fy`, …).
    pub name: &'static str,
    /// Type of its value.
    pub kind: Kind,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// Valid values.
    pub range: Range,
    /// One line: what it sets.
    pub doc: &'static str,
    /// A valid value, as TOML (for documentation and tests).
    pub example: &'static str,
}

/// Where a field lives, and so which names address it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Home {
    /// A shortcut only (`rigid_ratio`, `elements_per_link`, `formulation`).
    Shortcut,
    /// A link field: `name`, `link.name`, `linkK.name`.
    Link,
    /// `simulation.name`, and `name` when it is in [`SIMULATION_FIELDS`].
    Simulation,
    /// `base.name` (and `support` for `base.support`).
    Base,
    /// `initial.name`.
    Initial,
    /// `loadK.name`.
    Load,
    /// `jointK.name`.
    Joint,
    /// `actuatorK.name`.
    Actuator,
}

struct Field {
    home: Home,
    /// The last part of the name (`ea`, `profile.t0`).
    leaf: &'static str,
    kind: Kind,
    unit: &'static str,
    range: Range,
    doc: &'static str,
    example: &'static str,
}

use flexlink_solver::scenario as sc_;

const fn f(
    home: Home,
    leaf: &'static str,
    kind: Kind,
    unit: &'static str,
    range: Range,
    doc: &'static str,
    example: &'static str,
) -> Field {
    Field {
        home,
        leaf,
        kind,
        unit,
        range,
        doc,
        example,
    }
}

const fn between(lo: f64, hi: f64) -> Range {
    Range::Interval {
        lo,
        hi,
        lo_open: false,
    }
}

const fn above(lo: f64, hi: f64) -> Range {
    Range::Interval {
        lo,
        hi,
        lo_open: true,
    }
}

const MAX_ELEMENTS_PER_LINK: i64 = sc_::MAX_ELEMENTS_PER_LINK as i64;
const MAX_LINK_NUMBER: i64 = sc_::MAX_LINKS as i64;
const PROFILE_DOC_T0: &str = "time profile: switch (step) or start (ramp, pulse) time";

use Home::*;
use Kind::{Float, Integer, Text};

/// Every field a grid parameter can set, once.
const FIELDS: &[Field] = &[
    f(Shortcut, "rigid_ratio", Float, "-", Range::Rule("≥ 0 and < 0.5 (the zones must leave a flexible part)"), "rigid_left = rigid_right = ratio × length on every link", "0.05"),
    f(Shortcut, "elements_per_link", Integer, "-", Range::Integers(1, MAX_ELEMENTS_PER_LINK), "elements on every link (at most 4096 in the whole chain)", "4"),
    f(Shortcut, "formulation", Text, "-", Range::Named("formulation"), "rigid zones as partly rigid elements (proposed) or rigid bodies with constraints (conventional)", "\"proposed\""),
    f(Link, "length", Float, "m", between(sc_::MIN_LENGTH, sc_::MAX_LENGTH), "link length L_bm", "0.8"),
    f(Link, "ea", Float, "N", between(sc_::MIN_STIFFNESS, sc_::MAX_STIFFNESS), "axial stiffness EA", "1.8e7"),
    f(Link, "ei", Float, "N·m²", between(sc_::MIN_STIFFNESS, sc_::MAX_STIFFNESS), "bending stiffness EI", "13.5"),
    f(Link, "mass_per_length", Float, "kg/m", between(sc_::MIN_MASS_PER_LENGTH, sc_::MAX_MASS_PER_LENGTH), "mass per unit length ρ", "0.72"),
    f(Link, "alpha", Float, "1/s", between(0.0, sc_::MAX_ALPHA), "mass-proportional damping α", "0.1"),
    f(Link, "beta", Float, "s", between(0.0, sc_::MAX_BETA), "stiffness-proportional damping β", "1.6e-4"),
    f(Link, "rigid_left", Float, "m", between(0.0, sc_::MAX_LENGTH), "rigid zone at the link's first node L_rl (rigid_left + rigid_right < length)", "0.04"),
    f(Link, "rigid_right", Float, "m", between(0.0, sc_::MAX_LENGTH), "rigid zone at the link's last node L_rr (rigid_left + rigid_right < length)", "0.04"),
    f(Link, "elements", Integer, "-", Range::Integers(1, MAX_ELEMENTS_PER_LINK), "number of elements of the link (at most 4096 in the whole chain)", "4"),
    f(Link, "axial_strain", Text, "-", Range::Named("link.axial_strain"), "element strain measure: eq. (6) in node i's axes (paper), or co-rotational with the bending's shortening (chord)", "\"chord\""),
    f(Simulation, "end_time", Float, "s", between(sc_::MIN_TIME_STEP, sc_::MAX_TIME), "simulated time", "2e-3"),
    f(Simulation, "time_step", Float, "s", between(sc_::MIN_TIME_STEP, sc_::MAX_TIME), "fixed step (≤ end_time, at most 1e11 steps)", "1e-6"),
    f(Simulation, "sample_interval", Float, "s", above(0.0, f64::INFINITY), "output sampling interval, rounded to whole steps (default end_time / 500)", "1e-5"),
    f(Simulation, "blowup_factor", Float, "-", above(0.0, sc_::MAX_BLOWUP_FACTOR), "blow-up bound on nodal displacements, a multiple of the chain's length", "10.0"),
    f(Simulation, "mass_solver", Text, "-", Range::Named("simulation.mass_solver"), "linear solver of the reduced mass matrix", "\"dense\""),
    f(Simulation, "integrator", Text, "-", Range::Named("simulation.integrator"), "time integrator", "\"generalized_alpha\""),
    f(Simulation, "spectral_radius", Float, "-", between(0.0, 1.0), "generalized-α: spectral radius at infinite frequency (1 = no numerical damping)", "0.9"),
    f(Simulation, "newton_tolerance", Float, "-", above(0.0, 1e-2), "generalized-α: relative error of the accelerations at which Newton stops", "1e-6"),
    f(Simulation, "max_iterations", Integer, "-", Range::Integers(1, 100), "generalized-α: Newton iterations per attempt at a step", "8"),
    f(Base, "support", Text, "-", Range::Named("base.support"), "base support of the first link's first node", "\"pinned\""),
    f(Base, "x", Float, "m", Range::Magnitude(sc_::MAX_LENGTH), "base point x", "0.1"),
    f(Base, "y", Float, "m", Range::Magnitude(sc_::MAX_LENGTH), "base point y", "0.1"),
    f(Base, "angle", Float, "rad", Range::Magnitude(sc_::MAX_ANGLE), "orientation of the first link at rest", "0.5"),
    f(Initial, "angular_velocity", Float, "rad/s", Range::Magnitude(sc_::MAX_ANGULAR_VELOCITY), "initial rigid-body angular velocity about the base point (0 with a clamped base)", "0.5"),
    f(Load, "link", Integer, "-", Range::Integers(1, MAX_LINK_NUMBER), "loaded link, from 1 (an existing link)", "2"),
    f(Load, "at", Text, "-", Range::Rule("\"tip\", \"first\" or a node index along the link (an integer, 0 = first node)"), "loaded point of the link", "\"first\""),
    f(Load, "frame", Text, "-", Range::Named("load.frame"), "frame of fx, fy: global axes or the loaded node's (a follower load)", "\"link\""),
    f(Load, "fx", Float, "N", Range::Magnitude(sc_::MAX_FORCE), "force x component", "2.0"),
    f(Load, "fy", Float, "N", Range::Magnitude(sc_::MAX_FORCE), "force y component", "2.0"),
    f(Load, "moment", Float, "N·m", Range::Magnitude(sc_::MAX_FORCE), "moment about z", "0.5"),
    f(Load, "profile.kind", Text, "-", Range::Named("profile.kind"), "time profile multiplying the load (its other fields must fit the kind)", "\"pulse\""),
    f(Load, "profile.t0", Float, "s", Range::Magnitude(sc_::MAX_TIME), PROFILE_DOC_T0, "1e-4"),
    f(Load, "profile.t1", Float, "s", Range::Magnitude(sc_::MAX_TIME), "time profile: end of a ramp, switch of a pulse (> t0)", "6e-4"),
    f(Load, "profile.t2", Float, "s", Range::Magnitude(sc_::MAX_TIME), "time profile: end of a pulse (≥ t1)", "1.5e-3"),
    f(Load, "profile.frequency", Float, "Hz", Range::Magnitude(sc_::MAX_FREQUENCY), "sine profile: frequency", "50.0"),
    f(Load, "profile.phase", Float, "rad", Range::Magnitude(sc_::MAX_ANGLE), "sine profile: phase", "0.3"),
    f(Joint, "kind", Text, "-", Range::Named("joint.kind"), "revolute joint: perfect, or flexible (radial spring and damper)", "\"flexible\""),
    f(Joint, "radial_stiffness", Float, "N/m", between(sc_::MIN_STIFFNESS, sc_::MAX_STIFFNESS), "radial stiffness of a flexible joint", "1e7"),
    f(Joint, "radial_damping", Float, "N·s/m", between(0.0, sc_::MAX_STIFFNESS), "radial damping of a flexible joint", "10.0"),
    f(Actuator, "joint", Integer, "-", Range::Integers(0, MAX_LINK_NUMBER - 1), "driven joint: 0 the base (pinned), k between links k and k + 1", "0"),
    f(Actuator, "kind", Text, "-", Range::Named("actuator.kind"), "prescribed torque, prescribed motion, or PD servo on the relative angle", "\"pd\""),
    f(Actuator, "torque", Float, "N·m", Range::Magnitude(sc_::MAX_FORCE), "torque amplitude of a torque actuator", "0.5"),
    f(Actuator, "kp", Float, "N·m/rad", between(0.0, sc_::MAX_STIFFNESS), "proportional gain of a PD servo", "20.0"),
    f(Actuator, "kd", Float, "N·m·s/rad", between(0.0, sc_::MAX_STIFFNESS), "derivative gain of a PD servo", "0.5"),
    f(Actuator, "profile.kind", Text, "-", Range::Named("profile.kind"), "time profile multiplying the torque (its other fields must fit the kind)", "\"pulse\""),
    f(Actuator, "profile.t0", Float, "s", Range::Magnitude(sc_::MAX_TIME), PROFILE_DOC_T0, "1e-4"),
    f(Actuator, "profile.t1", Float, "s", Range::Magnitude(sc_::MAX_TIME), "time profile: end of a ramp, switch of a pulse (> t0)", "6e-4"),
    f(Actuator, "profile.t2", Float, "s", Range::Magnitude(sc_::MAX_TIME), "time profile: end of a pulse (≥ t1)", "1.5e-3"),
    f(Actuator, "profile.frequency", Float, "Hz", Range::Magnitude(sc_::MAX_FREQUENCY), "sine profile: frequency", "50.0"),
    f(Actuator, "profile.phase", Float, "rad", Range::Magnitude(sc_::MAX_ANGLE), "sine profile: phase", "0.3"),
    f(Actuator, "motion.kind", Text, "-", Range::Named("actuator.motion.kind"), "prescribed or reference relative angle of a motion or pd actuator", "\"cubic\""),
    f(Actuator, "motion.angle", Float, "rad", Range::Magnitude(sc_::MAX_ANGLE), "motion: final relative angle", "0.5"),
    f(Actuator, "motion.rise_time", Float, "s", between(sc_::MIN_TIME_STEP, sc_::MAX_TIME), "motion: rise time", "1e-3"),
    f(Actuator, "motion.t0", Float, "s", between(0.0, sc_::MAX_TIME), "motion: start time", "1e-4"),
    f(Actuator, "motion.rate", Float, "rad/s", Range::Magnitude(sc_::MAX_ANGULAR_VELOCITY), "motion: final rate (spin_up) or rate (constant_speed)", "4.0"),
];

/// Every grid parameter, shortcuts first then dotted forms, in the order
/// `sweep params` lists them: each field of [`FIELDS`] under every name
/// that [`apply`] accepts for it (`ea`, `link.ea`, `linkK.ea`).
pub fn declarations() -> &'static [ParamDecl] {
    static ALL: std::sync::OnceLock<Vec<ParamDecl>> = std::sync::OnceLock::new();
    ALL.get_or_init(|| {
        let mut short = Vec::new();
        let mut dotted = Vec::new();
        for fl in FIELDS {
            let decl = |name: &'static str| ParamDecl {
                name,
                kind: fl.kind,
                unit: fl.unit,
                range: fl.range,
                doc: fl.doc,
                example: fl.example,
            };
            // built once per process, from static parts
            let named = |prefix: &str| -> &'static str { format!("{prefix}{}", fl.leaf).leak() };
            match fl.home {
                Shortcut => short.push(decl(fl.leaf)),
                Link => {
                    if LINK_FIELDS.contains(&fl.leaf) {
                        short.push(decl(fl.leaf));
                    }
                    dotted.push(decl(named("link.")));
                    dotted.push(decl(named("linkK.")));
                }
                Simulation => {
                    if SIMULATION_FIELDS.contains(&fl.leaf) {
                        short.push(decl(fl.leaf));
                    }
                    dotted.push(decl(named("simulation.")));
                }
                Base => {
                    if fl.leaf == "support" {
                        short.push(decl("support"));
                    }
                    dotted.push(decl(named("base.")));
                }
                Initial => dotted.push(decl(named("initial."))),
                Load => dotted.push(decl(named("loadK."))),
                Joint => dotted.push(decl(named("jointK."))),
                Actuator => dotted.push(decl(named("actuatorK."))),
            }
        }
        short.extend(dotted);
        short
    })
}

/// The declaration of parameter `name` as written in a grid (`load2.fy` is
/// `loadK.fy`), if it is declared.
pub fn declaration(name: &str) -> Option<ParamDecl> {
    let generic = match name.split_once('.') {
        Some((head, rest)) => {
            let stem = head.trim_end_matches(|c: char| c.is_ascii_digit());
            if stem.len() < head.len() && ["link", "load", "joint", "actuator"].contains(&stem) {
                format!("{stem}K.{rest}")
            } else {
                name.to_string()
            }
        }
        None => name.to_string(),
    };
    declarations().iter().find(|d| d.name == generic).copied()
}

#[cfg(test)]
mod tests {
    //! The declarations and `apply` cannot drift apart: every declared
    //! parameter applies to a valid scenario and gives a valid scenario,
    //! and every shortcut `apply` accepts is declared.

    use super::*;
    use flexlink_solver::Scenario;

    /// Two links on a pinned base: a flexible joint, a PD servo at the base
    /// (parabolic motion), a torque actuator at the joint and a load, with
    /// pulse profiles, so that every declared field has something to set.
    const BASE: &str = r#"
[simulation]
end_time = 2e-3
time_step = 1e-6

[base]
support = "pinned"

[[link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
elements = 4

[[link]]
length = 0.8
ea = 1.8e7
ei = 13.5
mass_per_length = 0.72
elements = 4

[[joint]]
between = [1, 2]
kind = "flexible"
radial_stiffness = 1e8
radial_damping = 1.0

[[actuator]]
joint = 0
kind = "pd"
kp = 10.0
kd = 0.1
motion = { kind = "parabolic", angle = 0.2, rise_time = 1e-3, t0 = 0.0 }

[[actuator]]
joint = 1
kind = "torque"
torque = 0.1
profile = { kind = "pulse", t0 = 0.0, t1 = 5e-4, t2 = 1e-3 }

[[load]]
link = 2
at = "tip"
fy = 1.0
profile = { kind = "pulse", t0 = 0.0, t1 = 5e-4, t2 = 1e-3 }
"#;

    fn base() -> Value {
        let v: Value = toml::from_str(BASE).unwrap();
        let sc: Scenario = v.clone().try_into().unwrap();
        sc.validate("base").unwrap();
        v
    }

    /// `loadK.fy` as written for the first (or, for actuators, the second:
    /// the torque actuator) table.
    fn concrete(name: &str) -> String {
        name.replace("linkK.", "link1.")
            .replace("loadK.", "load1.")
            .replace("jointK.", "joint1.")
            .replace("actuatorK.profile", "actuator2.profile")
            .replace("actuatorK.torque", "actuator2.torque")
            .replace("actuatorK.", "actuator1.")
    }

    #[test]
    fn every_declared_parameter_applies_and_gives_a_valid_scenario() {
        let decls = declarations();
        assert!(decls.len() > 60, "{}", decls.len());
        let mut failures = Vec::new();
        for d in decls {
            let name = concrete(d.name);
            let mut tree = base();
            // a sine profile's fields need a sine profile
            if name.ends_with("profile.frequency") || name.ends_with("profile.phase") {
                let head = name.rsplit_once(".profile.").unwrap().0;
                let sine: Value =
                    toml::from_str::<toml::Table>("p = { kind = \"sine\", frequency = 1.0 }")
                        .unwrap()["p"]
                        .clone();
                apply(&mut tree, &format!("{head}.profile"), &sine).unwrap();
            }
            // a motion's rate needs a motion kind that takes one
            if name.ends_with("motion.rate") {
                let head = name.rsplit_once(".motion.").unwrap().0;
                let spin: Value = toml::from_str::<toml::Table>(
                    "m = { kind = \"spin_up\", rate = 1.0, rise_time = 1.0 }",
                )
                .unwrap()["m"]
                    .clone();
                apply(&mut tree, &format!("{head}.motion"), &spin).unwrap();
            }
            let value: Value = toml::from_str::<toml::Table>(&format!("v = {}", d.example))
                .unwrap_or_else(|e| panic!("{}: example {}: {e}", d.name, d.example))["v"]
                .clone();
            // the example has the declared type
            let kind_ok = match d.kind {
                Kind::Float => value.is_float(),
                Kind::Integer => value.is_integer(),
                Kind::Text => value.is_str(),
                Kind::Bool => value.is_bool(),
            };
            assert!(
                kind_ok,
                "{}: example {} is no {}",
                d.name,
                d.example,
                d.kind.name()
            );
            if let Range::Named(_) = d.range {
                let s = value.as_str().unwrap();
                assert!(d.range.values().contains(&s), "{}: {s}", d.name);
                assert!(!d.range.values().is_empty(), "{}", d.name);
            }
            if let Err(e) = apply(&mut tree, &name, &value) {
                failures.push(format!("{name}: apply: {e}"));
                continue;
            }
            match tree.try_into::<Scenario>() {
                Ok(sc) => {
                    if let Err(e) = sc.validate("test") {
                        failures.push(format!("{name} = {}: {e}", d.example));
                    }
                }
                Err(e) => failures.push(format!("{name} = {}: {e}", d.example)),
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    }

    #[test]
    fn every_shortcut_apply_accepts_is_declared() {
        let decls = declarations();
        let declared = |n: &str| decls.iter().any(|d| d.name == n);
        // every last part of a declared name, and every section: a name
        // `apply` takes without a dot is a shortcut and must be declared
        let mut candidates: Vec<String> = decls
            .iter()
            .flat_map(|d| d.name.split('.').map(str::to_string).collect::<Vec<_>>())
            .collect();
        for extra in [
            "simulation",
            "base",
            "initial",
            "link",
            "load",
            "joint",
            "actuator",
            "profile",
            "motion",
            "scenario",
            "title",
            "x",
            "y",
            "angle",
            "fx",
            "fy",
            "kp",
            "kd",
            "torque",
            "kind",
            "moment",
            "frame",
            "at",
            "t0",
            "t1",
            "t2",
            "angular_velocity",
            "radial_stiffness",
            "radial_damping",
            "between",
            "rigid",
            "rigid_zone",
            "dt",
        ] {
            candidates.push(extra.to_string());
        }
        candidates.sort();
        candidates.dedup();
        let one = Value::Integer(1);
        for n in candidates.iter().filter(|n| !n.contains('.')) {
            let mut tree = base();
            if apply(&mut tree, n, &one).is_ok() {
                assert!(declared(n), "`{n}` is accepted by apply but not declared");
            }
        }
        // and every declared shortcut is one apply accepts
        for d in decls.iter().filter(|d| !d.name.contains('.')) {
            let mut tree = base();
            let v: Value =
                toml::from_str::<toml::Table>(&format!("v = {}", d.example)).unwrap()["v"].clone();
            apply(&mut tree, d.name, &v).unwrap_or_else(|e| panic!("{}: {e}", d.name));
        }
        // the lists apply uses are all declared
        for n in LINK_FIELDS.iter().chain(SIMULATION_FIELDS) {
            assert!(declared(n), "{n}");
            assert!(
                declared(&format!("simulation.{n}")) || declared(&format!("link.{n}")),
                "{n}"
            );
        }
        for n in ["rigid_ratio", "elements_per_link", "support", "formulation"] {
            assert!(declared(n), "{n}");
        }
        // an unknown one is refused
        assert!(apply(&mut base(), "stiffness", &one).is_err());
    }
}
