//! Grid parameters: names that address fields of a scenario, and how a value
//! is applied to the scenario's TOML tree.
//!
//! A parameter is either a shortcut or a dotted path:
//!
//! | name | sets |
//! |---|---|
//! | `rigid_ratio` | `rigid_left = rigid_right = value × length` on every link (fraction of link length) |
//! | `elements_per_link` | `elements` on every link |
//! | `ea`, `ei`, `mass_per_length`, `alpha`, `beta`, `length`, `rigid_left`, `rigid_right`, `elements` | that field on every link |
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
