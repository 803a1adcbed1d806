//! Vehicle files: loading, `--set` overrides, validation and the built model.
//!
//! A vehicle file is TOML with `kind = "tendon"`, `"propeller"` or `"auv"`, the component tables
//! of that vehicle, a `[sim]` table (the two step sizes) and an optional `[maneuvers]` table.
//! Every table rejects unknown keys. Angles are written in degrees (`*_deg`) and converted to
//! radians once, when the model is built. Relative paths (the hull file, the propeller table)
//! are relative to the vehicle file, then found as [`crate::defaults`] says.
//!
//! The hull is shared by construction: a vehicle file names a hull file (`hull =
//! "../hulls/robosalmon.toml"`, relative to the vehicle file) instead of holding a `[hull]`
//! table, and both default vehicles include the same one. An inline `[hull]` table is still
//! accepted (the resolved files this program writes are self-contained).
//!
//! Any value may carry its provenance and range ([`crate::provenance`]); values outside their
//! stated range are listed in [`VehicleConfig::warnings`] (the binary refuses them under
//! `--strict`).
//!
//! Errors name the file (the hull file for hull keys) and, where known, the line; validation
//! errors name the key path and the value.

pub mod keys;
mod sources;
pub mod spec;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{LoadError, SimError};
use crate::maneuver::{self, Maneuver, ManeuverSettings, Metrics};
use crate::model::auv::{
    AutopilotParams, Auv, AuvDrive, AuvParams, AuvPropellerParams, ControlSurfaceParams,
};
use crate::model::hull::{Environment, HullParams, HullSpec, PartMass};
use crate::model::motor::DcMotorParams;
use crate::model::propeller_vehicle::{
    PropellerDrive, PropellerVehicle, PropellerVehicleParams, PropulsionParams,
};
use crate::model::rudder::{RudderParams, StabiliserParams};
use crate::model::servo::ServoParams;
use crate::model::tail::TailParams;
use crate::model::tendon::TendonParams;
use crate::model::tendon_vehicle::{
    FinThrustParams, TendonDrive, TendonVehicle, TendonVehicleParams,
};
use crate::provenance::{self, Annotation};
use crate::sim::{SimSettings, Trajectory};
pub use keys::{Key, Stated};
pub use sources::leaves;
pub use spec::{Assignment, KeyPath, ValueKind, VehicleSpec};

/// Version of the model, recorded in every output (bump when results change).
pub const MODEL_VERSION: &str = concat!("robosalmon-model/", env!("CARGO_PKG_VERSION"));

/// Which vehicle a file describes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum VehicleKind {
    /// The tendon-drive RoboSalmon: a servo bends a D-H tail through two tendons (Seed §2).
    Tendon,
    /// The propeller/rudder vehicle of the same size that the Seed compares the fish with (§5 of
    /// docs/model.md).
    Propeller,
    /// A torpedo AUV with rudder, stern planes and a propeller at a given speed, such as
    /// REMUS 100 (docs/model.md §11).
    Auv,
}

/// A tendon-vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TendonFile {
    /// Always `"tendon"`.
    pub kind: VehicleKind,
    /// Display name in tables and reports; empty (the default) means the file's stem.
    #[serde(default)]
    pub name: String,
    /// The water (`[environment]`): its density ρ.
    pub environment: Environment,
    /// The hull: a `hull = "…"` path to the shared hull file, or an inline `[hull]` (§1.3 of
    /// docs/model.md).
    pub hull: HullParams,
    /// The tail servo (`[servo]`) that pulls the tendons.
    pub servo: ServoParams,
    /// Servo-arm radius and tendon offset (`[tendon]`).
    pub tendon: TendonParams,
    /// Tail links and caudal-fin geometry (`[tail]`).
    pub tail: TailParams,
    /// Thrust and fin drag.
    pub thrust: FinThrustParams,
    /// Tail-beat frequency, amplitude and steering offset at full input (`[drive]`).
    pub drive: TendonDrive,
    /// The vehicle's own parts inside the hull's mass budget.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parts: BTreeMap<String, PartMass>,
    /// Fast and vehicle step sizes of the multirate loop (`[sim]`, s).
    pub sim: SimSettings,
    /// The manoeuvres' settings (`[maneuvers]`); the defaults when the table is absent.
    #[serde(default)]
    pub maneuvers: ManeuverSettings,
}

impl TendonFile {
    /// The model parameters the file gives.
    #[must_use]
    pub fn params(&self) -> TendonVehicleParams {
        TendonVehicleParams {
            environment: self.environment,
            hull: self.hull,
            servo: self.servo,
            tendon: self.tendon,
            tail: self.tail,
            thrust: self.thrust,
            drive: self.drive,
            parts: self.parts.clone(),
        }
    }
}

/// A propeller-vehicle file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PropellerFile {
    /// Always `"propeller"`.
    pub kind: VehicleKind,
    /// Display name in tables and reports; empty (the default) means the file's stem.
    #[serde(default)]
    pub name: String,
    /// The water (`[environment]`): its density ρ.
    pub environment: Environment,
    /// The hull: a `hull = "…"` path to the shared hull file, or an inline `[hull]` (§1.3 of
    /// docs/model.md).
    pub hull: HullParams,
    /// The propulsion motor (`[motor]`; an RS-540 proxy, docs/model.md §5.1).
    pub motor: DcMotorParams,
    /// Gearbox, propeller and hull-interaction constants (`[propulsion]`).
    pub propulsion: PropulsionParams,
    /// The rudder behind the propeller (`[rudder]`).
    pub rudder: RudderParams,
    /// The fixed cruciform stabiliser fins at the stern (`[stabiliser]`; area 0 for none).
    pub stabiliser: StabiliserParams,
    /// The servo that turns the rudder (`[rudder_servo]`).
    pub rudder_servo: ServoParams,
    /// Motor voltage at full throttle (`[drive]`).
    pub drive: PropellerDrive,
    /// The vehicle's own parts inside the hull's mass budget.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parts: BTreeMap<String, PartMass>,
    /// Fast and vehicle step sizes of the multirate loop (`[sim]`, s).
    pub sim: SimSettings,
    /// The manoeuvres' settings (`[maneuvers]`); the defaults when the table is absent.
    #[serde(default)]
    pub maneuvers: ManeuverSettings,
}

impl PropellerFile {
    /// The model parameters the file gives.
    #[must_use]
    pub fn params(&self) -> PropellerVehicleParams {
        PropellerVehicleParams {
            environment: self.environment,
            hull: self.hull,
            motor: self.motor,
            propulsion: self.propulsion.clone(),
            rudder: self.rudder,
            stabiliser: self.stabiliser,
            rudder_servo: self.rudder_servo,
            drive: self.drive,
            parts: self.parts.clone(),
        }
    }
}

/// A torpedo-AUV file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AuvFile {
    /// Always `"auv"`.
    pub kind: VehicleKind,
    /// Display name in tables and reports; empty (the default) means the file's stem.
    #[serde(default)]
    pub name: String,
    /// The water (`[environment]`): its density ρ.
    pub environment: Environment,
    /// The hull: a `hull = "…"` path to a hull file, given from its geometry or by
    /// coefficients (`hydrodynamics = "coefficients"`).
    pub hull: HullSpec,
    /// The rudder pair (`[rudder]`).
    pub rudder: ControlSurfaceParams,
    /// The stern-plane pair (`[stern_planes]`).
    pub stern_planes: ControlSurfaceParams,
    /// The propeller and its speed actuator (`[propeller]`).
    pub propeller: AuvPropellerParams,
    /// Full-throttle propeller speed (`[drive]`).
    pub drive: AuvDrive,
    /// The heading and depth autopilot (`[autopilot]`); absent: open loop.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub autopilot: Option<AutopilotParams>,
    /// Fast and vehicle step sizes of the multirate loop (`[sim]`, s).
    pub sim: SimSettings,
    /// The manoeuvres' settings (`[maneuvers]`); the defaults when the table is absent.
    #[serde(default)]
    pub maneuvers: ManeuverSettings,
}

impl AuvFile {
    /// The model parameters the file gives.
    #[must_use]
    pub fn params(&self) -> AuvParams {
        AuvParams {
            environment: self.environment,
            hull: self.hull,
            rudder: self.rudder,
            stern_planes: self.stern_planes,
            propeller: self.propeller,
            drive: self.drive,
            autopilot: self.autopilot,
        }
    }
}

/// The built model of any vehicle.
#[derive(Debug, Clone, PartialEq)]
pub enum Model {
    /// The built tendon-drive vehicle.
    Tendon(Box<TendonVehicle>),
    /// The built propeller/rudder vehicle.
    Propeller(Box<PropellerVehicle>),
    /// The built torpedo AUV.
    Auv(Box<Auv>),
}

impl Model {
    /// The built hull (mass, buoyancy, mass matrices) of any kind of vehicle.
    #[must_use]
    pub fn hull(&self) -> &crate::model::hull::Hull {
        use crate::model::vehicle::Vehicle as _;
        match self {
            Model::Tendon(v) => v.hull(),
            Model::Propeller(v) => v.hull(),
            Model::Auv(v) => v.hull(),
        }
    }
}

/// A vehicle file as parsed, of either kind: the typed form of the resolved file.
#[derive(Debug, Clone, PartialEq)]
pub enum VehicleFile {
    /// A tendon-vehicle file.
    Tendon(Box<TendonFile>),
    /// A propeller-vehicle file.
    Propeller(Box<PropellerFile>),
    /// A torpedo-AUV file.
    Auv(Box<AuvFile>),
}

/// A built vehicle: the runtime model of one design of a [`VehicleSpec`], with the step
/// sizes, manoeuvre settings and range warnings that go with it.
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleConfig {
    /// Where the vehicle file is.
    pub path: PathBuf,
    /// Display name (the file's `name`, else its stem).
    pub name: String,
    /// The built model.
    pub model: Model,
    /// Fast and vehicle step sizes of the multirate loop (s), from the file's `[sim]`.
    pub sim: SimSettings,
    /// The manoeuvres' settings, from the file's `[maneuvers]` or their defaults.
    pub maneuvers: ManeuverSettings,
    /// Values outside their stated ranges, one line each.
    pub warnings: Vec<String>,
    /// The parsed file with the design applied.
    pub file: VehicleFile,
    /// The spec with this design applied: further designs start from it.
    pub spec: VehicleSpec,
}

/// Where a vehicle named on the command line or in a study is: `tendon` / `propeller` are
/// `data/vehicles/<name>.toml` of the current folder, else the embedded defaults; any other
/// name is a path (see [`crate::defaults`] for the order).
#[must_use]
pub fn resolve_vehicle(name_or_path: &str) -> PathBuf {
    let shipped = crate::defaults::shipped_vehicle(name_or_path);
    crate::defaults::locate(None, shipped.as_deref().unwrap_or(name_or_path))
}

/// A vehicle as a study, comparison or identification file in the folder `dir` names it: a
/// shipped name as it is (for [`resolve_vehicle`]), else found from `dir` as
/// [`crate::defaults`] says.
#[must_use]
pub fn vehicle_named_in(dir: &Path, name: &str) -> String {
    if crate::defaults::shipped_vehicle(name).is_some() {
        return name.to_string();
    }
    crate::defaults::locate(Some(dir), name)
        .to_string_lossy()
        .into_owned()
}

impl VehicleConfig {
    /// Loads a vehicle file (or `tendon` / `propeller`) with `--set` overrides.
    ///
    /// # Errors
    /// One-line [`LoadError`]s naming the file, line or key, and value.
    pub fn load(name_or_path: &str, sets: &[String]) -> Result<Self, LoadError> {
        let spec = VehicleSpec::load(name_or_path)?;
        spec.build(&spec.parse_sets(sets)?)
    }

    /// As [`VehicleConfig::load`], from text already read (`path` names it and anchors
    /// relative paths).
    ///
    /// # Errors
    /// As [`VehicleConfig::load`].
    pub fn from_text(path: &Path, text: &str, sets: &[String]) -> Result<Self, LoadError> {
        let spec = VehicleSpec::from_text(path, text)?;
        spec.build(&spec.parse_sets(sets)?)
    }

    /// The hull file the vehicle file includes (`None`: an inline `[hull]` table).
    #[must_use]
    pub fn hull_file(&self) -> Option<&Path> {
        self.spec.hull_file()
    }

    /// Provenance and ranges of its values (hull values prefixed `hull.`).
    #[must_use]
    pub fn annotations(&self) -> &[Annotation] {
        self.spec.annotations()
    }

    /// The resolved values as a tree (defaults filled in, the design applied, the hull
    /// inline; plain values, no annotations).
    #[must_use]
    pub fn tree(&self) -> &toml::Table {
        self.spec.tree()
    }

    /// The fully resolved file as plain TOML text (defaults filled in, the design applied,
    /// the hull inline; every value a number or string, no annotations), in the order of
    /// the file's tables.
    #[must_use]
    pub fn resolved_toml(&self) -> String {
        let text = match &self.file {
            VehicleFile::Tendon(f) => toml::to_string(f),
            VehicleFile::Propeller(f) => toml::to_string(f),
            VehicleFile::Auv(f) => toml::to_string(f),
        };
        // A file struct that was deserialised serialises again.
        text.unwrap_or_default()
    }

    /// The resolved file with every annotation written back (`{ value, tag, range, source }`),
    /// as the vehicle files this program saves: self-contained (the hull inline) and carrying
    /// their ranges.
    #[must_use]
    pub fn annotated_toml(&self) -> String {
        self.portable_toml(None).0
    }

    /// The vehicle as a self-contained file for an output folder: annotations written back
    /// and, with `table_name`, the propeller table named by that file name (to be copied beside
    /// it); returns the text and the table to copy.
    #[must_use]
    pub fn portable_toml(&self, table_name: Option<&str>) -> (String, Option<PathBuf>) {
        let mut text = self.resolved_toml();
        let mut source = None;
        if let Some(name) = table_name {
            {
                if let Some(t) = provenance::value_at(self.tree(), "propulsion.table")
                    .and_then(toml::Value::as_str)
                {
                    source = Some(PathBuf::from(t));
                    let quoted = toml::Value::String(t.to_string()).to_string();
                    let renamed = toml::Value::String(name.to_string()).to_string();
                    text =
                        text.replace(&format!("table = {quoted}"), &format!("table = {renamed}"));
                }
            }
        }
        (provenance::annotate_text(&text, self.annotations()), source)
    }

    /// The annotation of a key path, if the file gives one.
    #[must_use]
    pub fn annotation(&self, key: &str) -> Option<&Annotation> {
        self.annotations().iter().find(|a| a.key == key)
    }

    /// Which vehicle this is.
    #[must_use]
    pub fn kind(&self) -> VehicleKind {
        match self.model {
            Model::Tendon(_) => VehicleKind::Tendon,
            Model::Propeller(_) => VehicleKind::Propeller,
            Model::Auv(_) => VehicleKind::Auv,
        }
    }

    /// Runs one manoeuvre with this file's step sizes and settings.
    ///
    /// # Errors
    /// A diverging simulation, or settings too short for the metric.
    pub fn run(&self, which: Maneuver) -> Result<(Metrics, Trajectory), SimError> {
        self.run_with(which, &self.sim)
    }

    /// Runs one manoeuvre with other step sizes (convergence studies).
    ///
    /// # Errors
    /// As [`VehicleConfig::run`].
    pub fn run_with(
        &self,
        which: Maneuver,
        sim: &SimSettings,
    ) -> Result<(Metrics, Trajectory), SimError> {
        match &self.model {
            Model::Tendon(v) => maneuver::run(v.as_ref(), sim, &self.maneuvers, which),
            Model::Propeller(v) => maneuver::run(v.as_ref(), sim, &self.maneuvers, which),
            Model::Auv(v) => maneuver::run(v.as_ref(), sim, &self.maneuvers, which),
        }
    }
}

/// Formats a value for a `key=value` override so that it reads back bit for bit.
#[must_use]
pub fn format_f64(v: f64) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}
