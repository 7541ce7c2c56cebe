//! The physical settings a grasp scene is simulated under, so that a result can be shown to
//! survive a change of them: the object's friction and mass, the squeeze that holds a recorded
//! posture, gravity, and the settling time per control step.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::preshape::SQUEEZE_DEG;

/// How gravity acts on the object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Gravity {
    /// The scene has no gravity; a replay pushes the object with its own weight along the
    /// scene's −z while it runs (the hold test chooses its own directions).
    #[default]
    Push,
    /// No gravity and no push.
    Off,
    /// Gravity on, the palm facing up: the object falls into the palm.
    PalmUp,
    /// Gravity on, the palm facing sideways: gravity along the palm, across the fingers.
    Sideways,
}

impl Gravity {
    /// The name `--physics gravity=…` takes.
    pub fn name(self) -> &'static str {
        match self {
            Gravity::Push => "push",
            Gravity::Off => "off",
            Gravity::PalmUp => "palm-up",
            Gravity::Sideways => "sideways",
        }
    }

    /// The scene's gravity vector (m/s²) for a hand: the palms face −y; sideways is along
    /// the palm, across the fingers (the hand file's `model.sideways_gravity`).
    pub fn vector(self, hand: crate::spec::Hand) -> [f64; 3] {
        match self {
            Gravity::Push | Gravity::Off => [0.0; 3],
            Gravity::PalmUp => [0.0, 9.81, 0.0],
            Gravity::Sideways => hand.spec().sim.sideways_gravity,
        }
    }
}

/// The physical settings of a grasp scene. [`Physics::default`] is what every shipped result
/// was simulated under.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Physics {
    /// The object's sliding friction coefficient μ (MuJoCo mixes it with the finger's by
    /// taking the larger; the hands' own geoms keep theirs).
    pub friction: f64,
    /// The object's mass as a multiple of the catalogue's (density 250 kg/m³).
    pub mass: f64,
    /// Degrees each flexion joint aims past a held posture.
    pub squeeze_deg: f64,
    /// How gravity acts.
    pub gravity: Gravity,
    /// Seconds a replay settles per control step.
    pub settle_s: f64,
}

/// The scenes' time step (s).
pub const TIMESTEP_S: f64 = 0.002;

impl Default for Physics {
    fn default() -> Self {
        Self {
            friction: 1.0,
            mass: 1.0,
            squeeze_deg: SQUEEZE_DEG,
            gravity: Gravity::Push,
            settle_s: 0.2,
        }
    }
}

impl Physics {
    /// Whether these are the default settings.
    pub fn is_default(&self) -> bool {
        *self == Physics::default()
    }

    /// Simulation steps a replay settles per control step (at least 10).
    pub fn settle_steps(&self) -> usize {
        ((self.settle_s / TIMESTEP_S).round() as usize).max(10)
    }

    /// Parse `friction=0.5,mass=2,squeeze=5,gravity=palm-up,settle=0.3` onto the defaults:
    /// each key at most once, every value checked; the message names the key and what was
    /// expected.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut p = Physics::default();
        let mut seen: Vec<&str> = Vec::new();
        for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some((key, value)) = part.split_once('=') else {
                return Err(format!(
                    "'{part}': expected key=value (keys: friction, mass, squeeze, gravity, settle)"
                ));
            };
            let (key, value) = (key.trim(), value.trim());
            if seen.contains(&key) {
                return Err(format!("'{key}' is given twice"));
            }
            seen.push(key);
            let number = |lo: f64, hi: f64, what: &str| -> Result<f64, String> {
                match value.parse::<f64>() {
                    Ok(v) if v.is_finite() && (lo..=hi).contains(&v) => Ok(v),
                    _ => Err(format!("{key}={value}: expected {what} from {lo} to {hi}")),
                }
            };
            match key {
                "friction" => p.friction = number(0.0, 10.0, "a friction coefficient")?,
                "mass" => p.mass = number(0.01, 100.0, "a multiple of the object's mass")?,
                "squeeze" => p.squeeze_deg = number(0.0, 45.0, "degrees")?,
                "settle" => p.settle_s = number(0.02, 5.0, "seconds")?,
                "gravity" => {
                    p.gravity = match value {
                        "push" => Gravity::Push,
                        "off" => Gravity::Off,
                        "palm-up" => Gravity::PalmUp,
                        "sideways" => Gravity::Sideways,
                        _ => {
                            return Err(format!(
                                "gravity={value}: expected push, off, palm-up or sideways"
                            ))
                        }
                    }
                }
                _ => {
                    return Err(format!(
                        "unknown physics setting '{key}' (keys: friction, mass, squeeze, gravity, settle)"
                    ))
                }
            }
        }
        Ok(p)
    }
}

impl fmt::Display for Physics {
    /// The settings that differ from the defaults, as `parse` reads them (`default` for none).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = Physics::default();
        let mut parts = Vec::new();
        if self.friction != d.friction {
            parts.push(format!("friction={}", self.friction));
        }
        if self.mass != d.mass {
            parts.push(format!("mass={}", self.mass));
        }
        if self.squeeze_deg != d.squeeze_deg {
            parts.push(format!("squeeze={}", self.squeeze_deg));
        }
        if self.gravity != d.gravity {
            parts.push(format!("gravity={}", self.gravity.name()));
        }
        if self.settle_s != d.settle_s {
            parts.push(format!("settle={}", self.settle_s));
        }
        if parts.is_empty() {
            write!(f, "default")
        } else {
            write!(f, "{}", parts.join(","))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_parse_onto_the_defaults_and_print_back() {
        let p = Physics::parse("friction=0.5, mass=2,squeeze=5,gravity=palm-up,settle=0.3")
            .expect("valid");
        assert_eq!(p.friction, 0.5);
        assert_eq!(p.mass, 2.0);
        assert_eq!(p.squeeze_deg, 5.0);
        assert_eq!(p.gravity, Gravity::PalmUp);
        assert_eq!(p.settle_steps(), 150);
        assert_eq!(Physics::parse(&p.to_string()), Ok(p));
        assert_eq!(
            Physics::parse("").map(|p| p.to_string()),
            Ok("default".into())
        );
        assert!(Physics::parse("friction=1").expect("valid").is_default());
        assert_eq!(Physics::default().settle_steps(), 100);
    }

    #[test]
    fn bad_settings_name_the_key_and_what_was_expected() {
        for (text, says) in [
            (
                "friction=-1",
                "friction=-1: expected a friction coefficient from 0 to 10",
            ),
            (
                "mass=abc",
                "mass=abc: expected a multiple of the object's mass",
            ),
            ("squeeze", "'squeeze': expected key=value"),
            (
                "gravity=down",
                "gravity=down: expected push, off, palm-up or sideways",
            ),
            ("density=3", "unknown physics setting 'density'"),
            ("mass=2,mass=3", "'mass' is given twice"),
            ("settle=inf", "settle=inf: expected seconds"),
        ] {
            let e = Physics::parse(text).expect_err(text);
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
