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

/// MuJoCo's constraint solver (`<option solver>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Solver {
    /// Newton's method (MuJoCo's default).
    #[default]
    Newton,
    /// Conjugate gradient.
    Cg,
    /// Projected Gauss-Seidel on the dual.
    Pgs,
}

impl Solver {
    /// The name `--physics solver=…` takes.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Newton => "newton",
            Solver::Cg => "cg",
            Solver::Pgs => "pgs",
        }
    }

    /// The MJCF attribute value.
    fn mjcf(self) -> &'static str {
        match self {
            Solver::Newton => "Newton",
            Solver::Cg => "CG",
            Solver::Pgs => "PGS",
        }
    }
}

/// The friction cone (`<option cone>`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Cone {
    /// Elliptic cones: exact Coulomb friction (the scenes' setting).
    #[default]
    Elliptic,
    /// Pyramidal cones: a polyhedral approximation, cheaper to solve.
    Pyramidal,
}

impl Cone {
    /// The name `--physics cone=…` takes (also the MJCF value).
    pub fn name(self) -> &'static str {
        match self {
            Cone::Elliptic => "elliptic",
            Cone::Pyramidal => "pyramidal",
        }
    }
}

/// MuJoCo's defaults for the solver settings the scenes leave alone.
const SOLVER_ITERATIONS: u32 = 100;
const SOLVER_TOLERANCE: f64 = 1e-8;

/// The physical settings of a grasp scene. [`Physics::default`] is what every shipped result
/// was simulated under. The solver settings are written only when they differ from the
/// defaults, so a result's key under earlier settings stays as it was.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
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
    /// The constraint solver.
    #[serde(skip_serializing_if = "is_default_solver")]
    pub solver: Solver,
    /// The solver's iteration cap.
    #[serde(skip_serializing_if = "is_default_iterations")]
    pub iterations: u32,
    /// The solver's tolerance (its early exit on a small relative cost improvement).
    #[serde(skip_serializing_if = "is_default_tolerance")]
    pub tolerance: f64,
    /// The friction cone.
    #[serde(skip_serializing_if = "is_default_cone")]
    pub cone: Cone,
}

fn is_default_solver(s: &Solver) -> bool {
    *s == Solver::default()
}
fn is_default_iterations(n: &u32) -> bool {
    *n == SOLVER_ITERATIONS
}
fn is_default_tolerance(t: &f64) -> bool {
    *t == SOLVER_TOLERANCE
}
fn is_default_cone(c: &Cone) -> bool {
    *c == Cone::default()
}

/// The keys `--physics` takes.
const KEYS: &str = "friction, mass, squeeze, gravity, settle, solver, iterations, tolerance, cone";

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
            solver: Solver::default(),
            iterations: SOLVER_ITERATIONS,
            tolerance: SOLVER_TOLERANCE,
            cone: Cone::default(),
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

    /// Whether the solver settings are the defaults (the scenes' own option, left as it is).
    pub fn has_default_solver(&self) -> bool {
        let d = Physics::default();
        (self.solver, self.iterations, self.tolerance, self.cone)
            == (d.solver, d.iterations, d.tolerance, d.cone)
    }

    /// The scene's `<option>` solver attributes under these settings.
    pub fn solver_attributes(&self) -> String {
        format!(
            r#"cone="{}" solver="{}" iterations="{}" tolerance="{:e}""#,
            self.cone.name(),
            self.solver.mjcf(),
            self.iterations,
            self.tolerance
        )
    }

    /// Parse `friction=0.5,mass=2,squeeze=5,gravity=palm-up,settle=0.3` onto the defaults:
    /// each key at most once, every value checked; the message names the key and what was
    /// expected.
    pub fn parse(text: &str) -> Result<Self, String> {
        let mut p = Physics::default();
        let mut seen: Vec<&str> = Vec::new();
        for part in text.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some((key, value)) = part.split_once('=') else {
                return Err(format!("'{part}': expected key=value (keys: {KEYS})"));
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
                "iterations" => {
                    p.iterations =
                        number(1.0, 10_000.0, "a whole number of iterations").and_then(|v| {
                            if v.fract() == 0.0 {
                                Ok(v as u32)
                            } else {
                                Err(format!("{key}={value}: expected a whole number"))
                            }
                        })?
                }
                "tolerance" => p.tolerance = number(0.0, 1.0, "a relative tolerance")?,
                "solver" => {
                    p.solver = match value {
                        "newton" => Solver::Newton,
                        "cg" => Solver::Cg,
                        "pgs" => Solver::Pgs,
                        _ => return Err(format!("solver={value}: expected newton, cg or pgs")),
                    }
                }
                "cone" => {
                    p.cone = match value {
                        "elliptic" => Cone::Elliptic,
                        "pyramidal" => Cone::Pyramidal,
                        _ => return Err(format!("cone={value}: expected elliptic or pyramidal")),
                    }
                }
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
                _ => return Err(format!("unknown physics setting '{key}' (keys: {KEYS})")),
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
        if self.solver != d.solver {
            parts.push(format!("solver={}", self.solver.name()));
        }
        if self.iterations != d.iterations {
            parts.push(format!("iterations={}", self.iterations));
        }
        if self.tolerance != d.tolerance {
            parts.push(format!("tolerance={:e}", self.tolerance));
        }
        if self.cone != d.cone {
            parts.push(format!("cone={}", self.cone.name()));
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
        let s =
            Physics::parse("solver=cg,iterations=30,tolerance=1e-6,cone=pyramidal").expect("valid");
        assert_eq!(
            (s.solver, s.iterations, s.tolerance, s.cone),
            (Solver::Cg, 30, 1e-6, Cone::Pyramidal)
        );
        assert_eq!(Physics::parse(&s.to_string()), Ok(s));
        assert_eq!(
            s.solver_attributes(),
            r#"cone="pyramidal" solver="CG" iterations="30" tolerance="1e-6""#
        );
        // MuJoCo's own defaults: naming them is the default physics.
        assert!(
            Physics::parse("solver=newton,iterations=100,tolerance=1e-8,cone=elliptic")
                .expect("valid")
                .is_default()
        );
    }

    #[test]
    fn the_solver_settings_are_written_only_when_they_differ() {
        // The default physics serialises as it did before the solver settings existed, so
        // the keys of results under it are unchanged; an earlier file without them reads back.
        let earlier =
            r#"{"friction":1.0,"mass":1.0,"squeeze_deg":15.0,"gravity":"push","settle_s":0.2}"#;
        let d = Physics::default();
        assert_eq!(serde_json::to_string(&d).expect("JSON"), earlier);
        assert_eq!(serde_json::from_str::<Physics>(earlier).expect("reads"), d);
        let cg = Physics {
            solver: Solver::Cg,
            ..d
        };
        let text = serde_json::to_string(&cg).expect("JSON");
        assert!(text.ends_with(r#""settle_s":0.2,"solver":"cg"}"#), "{text}");
        assert_eq!(serde_json::from_str::<Physics>(&text).expect("reads"), cg);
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
            ("solver=dual", "solver=dual: expected newton, cg or pgs"),
            ("cone=round", "cone=round: expected elliptic or pyramidal"),
            ("iterations=2.5", "iterations=2.5: expected a whole number"),
            (
                "iterations=0",
                "iterations=0: expected a whole number of iterations",
            ),
            ("tolerance=2", "tolerance=2: expected a relative tolerance"),
        ] {
            let e = Physics::parse(text).expect_err(text);
            assert!(e.contains(says), "{text}: {e}");
        }
    }
}
