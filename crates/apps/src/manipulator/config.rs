//! The TOML configuration of one study-C model (`assets/manipulator/*.toml`): every field is
//! required, has a unit, and is checked for physical sense with errors naming the file, the
//! key and the value.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{AppError, Result};

/// Arm topology.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArmKind {
    /// Serial two-link arm (shoulder on the platform, elbow motor on link 1's tip).
    Serial,
    /// Planar five-bar: two actuated links on the platform, two passive links meeting at
    /// the end effector.
    Parallel,
}

/// Simulation settings (paper Table 1 and integrator choices).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    /// Simulated time (s).
    pub duration: f64,
    /// Generalized-α time step (s).
    pub step: f64,
    /// Generalized-α spectral radius ρ∞ ∈ [0, 1].
    pub spectral_radius: f64,
    /// The integrator of the run. Default: generalized-α (`step`, `spectral_radius`); `bdf`
    /// is the variable-order, variable-step BDF (Gear's method, as the paper used) at
    /// `bdf_tolerance`.
    #[serde(default)]
    pub integrator: IntegratorKind,
    /// Relative and absolute local error tolerance of the BDF (on m, rad, m/s, rad/s).
    /// Default: 1e-6.
    #[serde(default = "default_bdf_tolerance")]
    pub bdf_tolerance: f64,
    /// Platform speed v (m/s).
    pub speed: f64,
    /// Payload mass at the end effector (kg).
    pub payload: f64,
    /// Payload moment of inertia about its centre (kg·m²).
    pub payload_inertia: f64,
    /// Gravitational acceleration (m/s²), acting along −y.
    pub gravity: f64,
}

/// Which integrator solves the constrained dynamics.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum IntegratorKind {
    /// Index-3 generalized-α (Arnold–Brüls) with the fixed `step`.
    #[default]
    GeneralizedAlpha,
    /// Variable-order, variable-step BDF on the stabilised index-2 form (`flexbody::Bdf`).
    Bdf,
}

fn default_bdf_tolerance() -> f64 {
    1e-6
}

/// The road bump (paper Table 1: A, H).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Road {
    /// Length of the cosine bump (m).
    pub bump_length: f64,
    /// Height of the bump (m).
    pub bump_height: f64,
    /// Where the bump starts, relative to the front wheel's contact point at t = 0 (m).
    pub bump_start: f64,
}

/// The wheeled, suspended platform (paper Table 2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Platform {
    /// Platform (body) mass (kg).
    pub mass: f64,
    /// Platform pitch moment of inertia about its centre of mass (kg·m²).
    pub inertia: f64,
    /// Rear wheel station behind the centre of mass (m).
    pub rear_wheel_offset: f64,
    /// Front wheel station ahead of the centre of mass (m).
    pub front_wheel_offset: f64,
    /// Height of the arm base above the platform's centre of mass (m).
    pub mount_height: f64,
    /// Distance between the two actuated joints of the parallel arm (m).
    pub base_width: f64,
    /// Mass of each wheel (kg).
    pub wheel_mass: f64,
    /// Wheel moment of inertia (kg·m²).
    pub wheel_inertia: f64,
    /// Unloaded tyre radius (m).
    pub wheel_radius: f64,
    /// Suspension strut free length (platform centre height above the wheel centre when
    /// the spring is unloaded) (m).
    pub suspension_free_length: f64,
    /// Suspension stiffness K_s (N/m), per wheel.
    pub suspension_stiffness: f64,
    /// Suspension damping C_s (N·s/m), per wheel.
    pub suspension_damping: f64,
    /// Tyre radial stiffness K_t (N/m), per wheel.
    pub tyre_stiffness: f64,
    /// Tyre radial damping C_t (N·s/m), per wheel.
    pub tyre_damping: f64,
}

/// One link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Name (used in outputs and errors).
    pub name: String,
    /// Length (m).
    pub length: f64,
    /// Mass (kg).
    pub mass: f64,
}

/// Links: material, section and mesh (paper Tables 3–4), and the list of links.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Links {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio ν (-), for G = E / 2(1 + ν).
    pub poisson: f64,
    /// Diameter of the solid circular section (m).
    pub diameter: f64,
    /// Timoshenko elements per flexible link.
    pub elements: usize,
    /// Stiffness-proportional structural damping β (s).
    pub structural_damping: f64,
    /// Serial: [link 1, link 2]. Parallel: [active left, active right, passive left,
    /// passive right].
    pub link: Vec<Link>,
}

/// Flexible joints (paper Tables 3–4: K_j, I).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Joints {
    /// Torsional stiffness K_j of each actuated joint (N·m/rad).
    pub stiffness: Vec<f64>,
    /// Torsional damping of each actuated joint (N·m·s/rad).
    pub damping: Vec<f64>,
    /// Reflected rotor inertia of each actuated joint (kg·m²).
    pub rotor_inertia: Vec<f64>,
    /// Rotor mass of each actuated joint (kg).
    pub rotor_mass: Vec<f64>,
}

/// The prescribed end-effector task, in the platform frame relative to the arm base centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    /// Start point (m).
    pub start: [f64; 2],
    /// End point (m), reached at `simulation.duration` along a straight line with a
    /// minimum-jerk (quintic) time law.
    pub end: [f64; 2],
    /// Assembly branch: +1 or −1 (serial: elbow sign; parallel: outward/inward knees).
    pub branch: f64,
}

/// A complete study-C configuration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManipulatorConfig {
    /// Short name (SFLM, SFLJM, PRM, PFLJM).
    pub name: String,
    /// One-line description.
    pub description: String,
    /// Serial or parallel arm.
    pub arm: ArmKind,
    /// Links are floating-frame Timoshenko beams (else rigid bodies).
    pub flexible_links: bool,
    /// Actuated joints are torsional springs behind a driven rotor (else ideal).
    pub flexible_joints: bool,
    /// Table 1 and integrator.
    pub simulation: Simulation,
    /// Road bump.
    pub road: Road,
    /// Platform (Table 2).
    pub platform: Platform,
    /// Links (Tables 3–4).
    pub links: Links,
    /// Flexible joints (Tables 3–4).
    pub joints: Joints,
    /// End-effector task.
    pub task: Task,
}

/// The four bundled configurations (file name, TOML text).
pub const BUNDLED: [(&str, &str); 4] = [
    (
        "assets/manipulator/sflm.toml",
        include_str!("../../../../assets/manipulator/sflm.toml"),
    ),
    (
        "assets/manipulator/sfljm.toml",
        include_str!("../../../../assets/manipulator/sfljm.toml"),
    ),
    (
        "assets/manipulator/prm.toml",
        include_str!("../../../../assets/manipulator/prm.toml"),
    ),
    (
        "assets/manipulator/pfljm.toml",
        include_str!("../../../../assets/manipulator/pfljm.toml"),
    ),
];

/// A configuration error naming the file, the key and the value.
pub(crate) fn config_error(
    file: &str,
    key: &str,
    value: impl std::fmt::Display,
    why: &str,
) -> AppError {
    AppError::Usage(format!("{file}: `{key}` = {value}: {why}"))
}

impl ManipulatorConfig {
    /// Parses and validates TOML text; `file` names the source in errors.
    ///
    /// # Errors
    /// [`AppError::Usage`] naming the file, the key and the value (missing keys, unknown
    /// keys, non-physical values).
    pub fn from_toml(file: &str, text: &str) -> Result<Self> {
        let cfg: Self = toml::from_str(text)
            .map_err(|e| AppError::Usage(format!("{file}: {}", e.to_string().trim())))?;
        cfg.validate(file)?;
        Ok(cfg)
    }

    /// Reads a configuration file.
    ///
    /// # Errors
    /// [`AppError::Io`] or those of [`ManipulatorConfig::from_toml`].
    pub fn from_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| AppError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml(&path.display().to_string(), &text)
    }

    /// Checks every value for physical sense.
    ///
    /// # Errors
    /// [`AppError::Usage`] naming the file, key and value.
    pub fn validate(&self, file: &str) -> Result<()> {
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(config_error(file, key, v, "must be finite and > 0"))
            }
        };
        let nonneg = |key: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(config_error(file, key, v, "must be finite and >= 0"))
            }
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(config_error(file, key, v, "must be finite"))
            }
        };
        let s = &self.simulation;
        pos("simulation.duration", s.duration)?;
        pos("simulation.step", s.step)?;
        if s.step > s.duration {
            return Err(config_error(
                file,
                "simulation.step",
                s.step,
                "must not exceed simulation.duration",
            ));
        }
        if !(0.0..=1.0).contains(&s.spectral_radius) {
            return Err(config_error(
                file,
                "simulation.spectral_radius",
                s.spectral_radius,
                "must be in [0, 1]",
            ));
        }
        if !(s.bdf_tolerance > 0.0 && s.bdf_tolerance <= 1e-2) {
            return Err(config_error(
                file,
                "simulation.bdf_tolerance",
                s.bdf_tolerance,
                "must be in (0, 1e-2]",
            ));
        }
        finite("simulation.speed", s.speed)?;
        nonneg("simulation.payload", s.payload)?;
        pos("simulation.payload_inertia", s.payload_inertia)?;
        nonneg("simulation.gravity", s.gravity)?;
        pos("road.bump_length", self.road.bump_length)?;
        finite("road.bump_height", self.road.bump_height)?;
        finite("road.bump_start", self.road.bump_start)?;
        let p = &self.platform;
        pos("platform.mass", p.mass)?;
        pos("platform.inertia", p.inertia)?;
        pos("platform.rear_wheel_offset", p.rear_wheel_offset)?;
        pos("platform.front_wheel_offset", p.front_wheel_offset)?;
        finite("platform.mount_height", p.mount_height)?;
        pos("platform.base_width", p.base_width)?;
        pos("platform.wheel_mass", p.wheel_mass)?;
        pos("platform.wheel_inertia", p.wheel_inertia)?;
        pos("platform.wheel_radius", p.wheel_radius)?;
        pos("platform.suspension_free_length", p.suspension_free_length)?;
        pos("platform.suspension_stiffness", p.suspension_stiffness)?;
        nonneg("platform.suspension_damping", p.suspension_damping)?;
        pos("platform.tyre_stiffness", p.tyre_stiffness)?;
        nonneg("platform.tyre_damping", p.tyre_damping)?;
        let l = &self.links;
        pos("links.youngs_modulus", l.youngs_modulus)?;
        if !(l.poisson.is_finite() && l.poisson > -1.0 && l.poisson < 0.5) {
            return Err(config_error(
                file,
                "links.poisson",
                l.poisson,
                "must be in (-1, 0.5)",
            ));
        }
        pos("links.diameter", l.diameter)?;
        if l.elements == 0 {
            return Err(config_error(file, "links.elements", 0, "must be >= 1"));
        }
        nonneg("links.structural_damping", l.structural_damping)?;
        let nlinks = match self.arm {
            ArmKind::Serial => 2,
            ArmKind::Parallel => 4,
        };
        if l.link.len() != nlinks {
            return Err(config_error(
                file,
                "links.link",
                format!("{} entries", l.link.len()),
                if nlinks == 2 {
                    "a serial arm needs 2 links"
                } else {
                    "a parallel arm needs 4 links (active left, active right, passive left, passive right)"
                },
            ));
        }
        for (i, k) in l.link.iter().enumerate() {
            pos(&format!("links.link[{i}].length"), k.length)?;
            pos(&format!("links.link[{i}].mass"), k.mass)?;
        }
        let j = &self.joints;
        for (key, v) in [
            ("joints.stiffness", &j.stiffness),
            ("joints.damping", &j.damping),
            ("joints.rotor_inertia", &j.rotor_inertia),
            ("joints.rotor_mass", &j.rotor_mass),
        ] {
            if v.len() != 2 {
                return Err(config_error(
                    file,
                    key,
                    format!("{} entries", v.len()),
                    "needs one value per actuated joint (2)",
                ));
            }
            for (i, &x) in v.iter().enumerate() {
                let k = format!("{key}[{i}]");
                if key == "joints.damping" {
                    nonneg(&k, x)?;
                } else {
                    pos(&k, x)?;
                }
            }
        }
        for (key, v) in [("task.start", self.task.start), ("task.end", self.task.end)] {
            if v.iter().any(|x| !x.is_finite()) {
                return Err(config_error(file, key, format!("{v:?}"), "must be finite"));
            }
        }
        if self.task.branch.abs() != 1.0 {
            return Err(config_error(
                file,
                "task.branch",
                self.task.branch,
                "must be +1 or -1",
            ));
        }
        Ok(())
    }
}
