//! Loading a robot: a preset or a `--robot` TOML file, then `--profile` files merged over it,
//! then `--set section.key=value` overrides, then validation.
//!
//! Robot files are strict inside `[robot]`, `[camera]` and `[compute]` (an unknown key there is a
//! typo and an error naming its line); other sections and top-level keys (e.g. a profile's
//! `[fit]` or `[machine]` metadata) are ignored with a warning. Profiles are lenient everywhere:
//! unknown keys are ignored with a warning.

use std::collections::BTreeMap;
use std::path::Path;

use crate::error::{from_toml_error, DesignError};
use crate::robot::Robot;
use crate::schema::{self, Kind, SECTIONS};

/// Sections a `parallax fit` profile carries as its record (the fit and the machine it
/// measured), read by people, not by the design.
const PROFILE_RECORD_SECTIONS: [&str; 2] = ["fit", "machine"];

/// The keys of `[compute]` that give the power one way or the other; a layer that sets one
/// removes the other from the layers below it.
const POWER_KEYS: [&str; 2] = ["chi_w_ns", "power_w"];
/// The `--set` value that removes an optional key.
pub const UNSET_VALUE: &str = "none";

/// Builds a [`Robot`] from layers; later layers win key by key.
#[derive(Debug, Clone, Default)]
pub struct RobotLoader {
    table: toml::Table,
    origins: BTreeMap<String, String>,
    warnings: Vec<String>,
}

/// Whether unknown keys inside the known sections are errors.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Strictness {
    Strict,
    Lenient,
}

impl RobotLoader {
    /// Starts from an in-code robot (e.g. a preset); `label` names it in messages.
    pub fn from_robot(robot: &Robot, label: &str) -> Result<Self, DesignError> {
        let table = toml::Table::try_from(robot).map_err(DesignError::Serialize)?;
        let mut loader = Self::default();
        loader.merge(table, None, label, Strictness::Strict)?;
        Ok(loader)
    }

    /// Starts from a built-in preset (see [`crate::presets::NAMES`]).
    pub fn from_preset(name: &str) -> Result<Self, DesignError> {
        let robot = crate::presets::by_name(name)?;
        Self::from_robot(&robot, &format!("preset {name}"))
    }

    /// Starts from a robot TOML file.
    pub fn from_file(path: &Path) -> Result<Self, DesignError> {
        let text = read(path)?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Starts from robot TOML text; `file` names it in messages.
    pub fn from_toml_str(text: &str, file: &str) -> Result<Self, DesignError> {
        let mut loader = Self::default();
        let table = parse(text, file)?;
        loader.merge(table, Some(text), file, Strictness::Strict)?;
        Ok(loader)
    }

    /// Merges a profile file (e.g. the `[compute]` written by `parallax fit`) over the robot.
    pub fn merge_profile_file(&mut self, path: &Path) -> Result<(), DesignError> {
        let text = read(path)?;
        self.merge_profile_str(&text, &path.display().to_string())
    }

    /// Merges profile TOML text over the robot; unknown sections and keys are ignored.
    pub fn merge_profile_str(&mut self, text: &str, file: &str) -> Result<(), DesignError> {
        let table = parse(text, file)?;
        self.merge(table, Some(text), file, Strictness::Lenient)
    }

    /// Applies one `section.key=value` override; `value` = `none` removes an optional key.
    pub fn set(&mut self, assignment: &str) -> Result<(), DesignError> {
        let bad = || DesignError::BadAssignment(assignment.to_string());
        let (full_key, raw) = assignment.split_once('=').ok_or_else(bad)?;
        let (full_key, raw) = (full_key.trim(), raw.trim());
        let (section, key) = full_key.split_once('.').ok_or_else(bad)?;
        let origin = format!("--set {assignment}");
        let spec = schema::find(section, key).ok_or_else(|| DesignError::UnknownKey {
            key: full_key.to_string(),
            origin: "--set".to_string(),
            known: schema::known_keys(section),
        })?;
        if raw == UNSET_VALUE && !spec.required {
            if let Some(t) = self
                .table
                .get_mut(section)
                .and_then(toml::Value::as_table_mut)
            {
                t.remove(key);
            }
            self.origins.insert(spec.full_key(), origin);
            return Ok(());
        }
        let value = parse_scalar(raw, spec.kind).ok_or_else(|| DesignError::WrongType {
            key: spec.full_key(),
            origin: origin.clone(),
            expected: match spec.kind {
                Kind::Float => "a number".to_string(),
                Kind::Int => "an integer".to_string(),
                Kind::Bool => "true or false".to_string(),
            },
            found: format!("`{raw}`"),
        })?;
        let mut section_table = toml::Table::new();
        section_table.insert(key.to_string(), value);
        let mut layer = toml::Table::new();
        layer.insert(section.to_string(), toml::Value::Table(section_table));
        self.merge(layer, None, &origin, Strictness::Strict)
    }

    /// Warnings collected while merging (ignored sections and keys).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The merged, validated robot.
    pub fn build(&self) -> Result<Robot, DesignError> {
        let origins = &self.origins;
        let origin = |key: &str| origins.get(key).cloned().unwrap_or_default();
        schema::check_table(&self.table, &origin)?;
        let robot: Robot = toml::Value::Table(self.table.clone())
            .try_into()
            .map_err(|e: toml::de::Error| DesignError::Internal(e.message().to_string()))?;
        schema::check_rules(&robot)?;
        Ok(robot)
    }

    fn merge(
        &mut self,
        layer: toml::Table,
        text: Option<&str>,
        label: &str,
        strictness: Strictness,
    ) -> Result<(), DesignError> {
        for (name, value) in layer {
            let toml::Value::Table(entries) = value else {
                self.warnings.push(format!(
                    "{label}: ignoring top-level key `{name}` (not a section)"
                ));
                continue;
            };
            if PROFILE_RECORD_SECTIONS.contains(&name.as_str()) {
                // what `parallax fit` records beside [compute] (its inputs): not for design
                continue;
            }
            if !SECTIONS.contains(&name.as_str()) {
                self.warnings.push(format!(
                    "{label}: ignoring section [{name}] (not a robot section)"
                ));
                continue;
            }
            let target = self
                .table
                .entry(name.clone())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            let Some(target) = target.as_table_mut() else {
                return Err(DesignError::Internal(format!(
                    "section [{name}] is not a table"
                )));
            };
            if name == "compute" {
                for [key, other] in [POWER_KEYS, [POWER_KEYS[1], POWER_KEYS[0]]] {
                    if entries.contains_key(key) && !entries.contains_key(other) {
                        target.remove(other);
                    }
                }
                if let Some(note) = hold_chi_across_a_new_clock(target, &entries, label) {
                    self.warnings.push(note);
                }
            }
            for (key, value) in entries {
                let full = format!("{name}.{key}");
                let origin = match text.and_then(|t| key_line(t, &name, &key)) {
                    Some(line) => format!("{label} line {line}"),
                    None => label.to_string(),
                };
                let Some(spec) = schema::find(&name, &key) else {
                    if strictness == Strictness::Strict {
                        return Err(DesignError::UnknownKey {
                            key: full,
                            origin,
                            known: schema::known_keys(&name),
                        });
                    }
                    self.warnings
                        .push(format!("{origin}: ignoring unknown key `{full}`"));
                    continue;
                };
                let value = spec.check(&value, &origin)?;
                target.insert(key, value);
                self.origins.insert(full, origin);
            }
        }
        Ok(())
    }
}

/// A layer that changes `clock_mhz` but gives no power over a lower layer's `power_w`
/// (the power at the old clock): the CPU's χ = P·T_clk (eq. 16) is what stays, so the
/// power is turned into χ at the old clock and scales with the new one (eq. 15). Returns
/// the note saying so.
fn hold_chi_across_a_new_clock(
    target: &mut toml::Table,
    entries: &toml::Table,
    label: &str,
) -> Option<String> {
    let new_clock = entries
        .get("clock_mhz")?
        .as_float()
        .or_else(|| entries.get("clock_mhz")?.as_integer().map(|v| v as f64))?;
    if POWER_KEYS.iter().any(|k| entries.contains_key(*k)) {
        return None;
    }
    let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let old_clock = target.get("clock_mhz").and_then(number)?;
    let power_w = target.get("power_w").and_then(number)?;
    if !(old_clock > 0.0 && new_clock > 0.0) || old_clock == new_clock {
        return None;
    }
    let chi = crate::equations::power_coefficient_w_ns(power_w, 1e3 / old_clock);
    target.remove("power_w");
    target.insert("chi_w_ns".into(), toml::Value::Float(chi));
    Some(format!(
        "{label}: compute.clock_mhz {old_clock} -> {new_clock} MHz: power_w {power_w} W was the power at {old_clock} MHz, \
         so the CPU's chi = {chi:.1} W ns (eq. 16) is held and the power scales with the clock (eq. 15); \
         set compute.power_w too to hold the power instead"
    ))
}

/// Loads a robot the way `parallax design` does: `robot_file` or else `preset`, then each
/// profile, then each `--set`. Returns the robot and the warnings.
pub fn load_robot(
    robot_file: Option<&Path>,
    preset: &str,
    profiles: &[&Path],
    sets: &[&str],
) -> Result<(Robot, Vec<String>), DesignError> {
    let mut loader = match robot_file {
        Some(path) => RobotLoader::from_file(path)?,
        None => RobotLoader::from_preset(preset)?,
    };
    for profile in profiles {
        loader.merge_profile_file(profile)?;
    }
    for set in sets {
        loader.set(set)?;
    }
    let robot = loader.build().map_err(|e| match e {
        // name the sources a missing key was looked for in
        DesignError::Missing { key, hint } => {
            let mut sources: Vec<String> = vec![match robot_file {
                Some(path) => path.display().to_string(),
                None => format!("preset `{preset}`"),
            }];
            sources.extend(profiles.iter().map(|p| format!("profile {}", p.display())));
            if !sets.is_empty() {
                sources.push("--set".into());
            }
            DesignError::Missing {
                key,
                hint: format!("{hint}; not in {}", sources.join(", ")),
            }
        }
        other => other,
    })?;
    Ok((robot, loader.warnings().to_vec()))
}

fn read(path: &Path) -> Result<String, DesignError> {
    std::fs::read_to_string(path).map_err(|error| DesignError::Io {
        path: path.to_path_buf(),
        error,
    })
}

fn parse(text: &str, file: &str) -> Result<toml::Table, DesignError> {
    text.parse::<toml::Table>()
        .map_err(|e| from_toml_error(file, text, &e))
}

fn parse_scalar(raw: &str, kind: Kind) -> Option<toml::Value> {
    match kind {
        Kind::Bool => raw.parse::<bool>().ok().map(toml::Value::Boolean),
        Kind::Int => raw.parse::<i64>().ok().map(toml::Value::Integer),
        Kind::Float => raw
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .map(toml::Value::Float),
    }
}

/// The 1-based line of `key` in `[section]` of TOML `text` (plain `key = …` lines under a
/// `[section]` header, or dotted `section.key = …` at the top), for messages.
pub fn key_line(text: &str, section: &str, key: &str) -> Option<usize> {
    let mut current = String::new();
    for (index, line) in text.lines().enumerate() {
        let trimmed = line.trim();
        if let Some(header) = trimmed.strip_prefix('[') {
            current = header
                .split(']')
                .next()
                .unwrap_or_default()
                .trim()
                .to_string();
            continue;
        }
        let Some((lhs, _)) = trimmed.split_once('=') else {
            continue;
        };
        let lhs: String = lhs
            .chars()
            .filter(|c| !c.is_whitespace() && *c != '"')
            .collect();
        let dotted = format!("{section}.{key}");
        if (current == section && lhs == key) || (current.is_empty() && lhs == dotted) {
            return Some(index + 1);
        }
    }
    None
}

/// The matcher a `parallax fit` profile measured: its `[fit] algorithm` (`bm`, `sgm`), `None`
/// when the profile does not say (older profiles, hand-written ones).
pub fn profile_algorithm(path: &Path) -> Result<Option<String>, DesignError> {
    let text = read(path)?;
    let table = parse(&text, &path.display().to_string())?;
    Ok(table
        .get("fit")
        .and_then(|fit| fit.get("algorithm"))
        .and_then(toml::Value::as_str)
        .map(str::to_string))
}

/// One configuration to compare: how it is named, the matcher its profile measured, where it
/// came from, and the robot.
#[derive(Debug, Clone)]
pub struct Alternative {
    /// The profile's algorithm, else the profile's file stem (`robot` for no profile).
    pub label: String,
    /// `[fit] algorithm` of the profile, when it names one.
    pub algorithm: Option<String>,
    /// The profile file (empty for the robot without a compared profile).
    pub profile: String,
    pub robot: Robot,
}

/// Loads the robot as [`load_robot`] does, and once more per `compare` profile (merged after
/// the `profiles`, before the `sets`), e.g. one profile per matcher. The first alternative is
/// the robot itself, labelled by the last of `profiles` that names an algorithm.
pub fn load_alternatives(
    robot_file: Option<&Path>,
    preset: &str,
    profiles: &[&Path],
    compare: &[&Path],
    sets: &[&str],
) -> Result<(Vec<Alternative>, Vec<String>), DesignError> {
    let (robot, mut warnings) = load_robot(robot_file, preset, profiles, sets)?;
    let mut base_algorithm = None;
    for profile in profiles {
        if let Some(a) = profile_algorithm(profile)? {
            base_algorithm = Some(a);
        }
    }
    let base_profile = profiles
        .last()
        .map_or(String::new(), |p| p.display().to_string());
    let mut out = vec![Alternative {
        label: base_algorithm.clone().unwrap_or_else(|| {
            profiles
                .last()
                .map_or("robot".to_string(), |p| file_stem(p))
        }),
        algorithm: base_algorithm,
        profile: base_profile,
        robot,
    }];
    for extra in compare {
        let mut layers: Vec<&Path> = profiles.to_vec();
        layers.push(extra);
        let (robot, more) = load_robot(robot_file, preset, &layers, sets)?;
        for w in more {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        let algorithm = profile_algorithm(extra)?;
        out.push(Alternative {
            label: algorithm.clone().unwrap_or_else(|| file_stem(extra)),
            algorithm,
            profile: extra.display().to_string(),
            robot,
        });
    }
    Ok((out, warnings))
}

fn file_stem(path: &Path) -> String {
    path.file_stem().map_or_else(
        || path.display().to_string(),
        |s| s.to_string_lossy().into_owned(),
    )
}
