//! The stored form of a comparison: `comparison.json` (every vehicle, its parameters with
//! provenance and its metrics per manoeuvre) and the columns of `traces.parquet`. The runner
//! ([`super::write_tables`]) writes these types and the report (`report::compare`) reads them
//! back, so the two share one definition of the file.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::config::VehicleKind;
use crate::maneuver::Maneuver;

/// One stored run (vehicle × manoeuvre).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredRun {
    /// The manoeuvre that was run.
    pub maneuver: Maneuver,
    /// Why the run failed (`None`: it ran).
    pub error: Option<String>,
    /// Wall-clock time of the simulation (s).
    pub wall_time_s: f64,
    /// Metrics by name (null when not defined).
    pub metrics: BTreeMap<String, Option<f64>>,
}

/// One parameter of a vehicle, with its provenance.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredParameter {
    /// Key path (`hull.mass_kg`).
    pub key: String,
    /// Value as written in TOML.
    pub value: String,
    /// The source or justification the file gives, the comment of the vehicle file, or how
    /// the value came about.
    pub provenance: String,
    /// Provenance tag `S`, `D` or `E`, when the file gives one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tag: Option<String>,
    /// The `[lo, hi]` range the file states for the value; `None` when it states none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<(f64, f64)>,
}

/// One stored vehicle.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct StoredVehicle {
    /// The label in tables and legends (unique within the comparison).
    pub label: String,
    /// The vehicle's own name.
    pub name: String,
    /// `tendon` or `propeller`.
    pub kind: VehicleKind,
    /// The vehicle file as given.
    pub file: String,
    /// Resolved vehicle file in the folder.
    pub resolved: String,
    /// The hull file it includes (`None`: an inline hull).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hull_file: Option<String>,
    /// Fast (actuator) step (s).
    pub dt_fast_s: f64,
    /// Vehicle step (s).
    pub dt_vehicle_s: f64,
    /// Parameters with provenance.
    pub parameters: Vec<StoredParameter>,
    /// Runs, in the order of the manoeuvres.
    pub runs: Vec<StoredRun>,
}

/// `comparison.json`: everything about a comparison but its time series.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Stored {
    /// Always `comparison`.
    pub kind: String,
    /// The comparison's name (the report's title).
    pub name: String,
    /// One sentence on its purpose (may be empty).
    pub description: String,
    /// Model version that made it.
    pub model_version: String,
    /// Whether the report shows the Seed's numbers and findings.
    pub seed_reference: bool,
    /// The manoeuvres, in order.
    pub maneuvers: Vec<Maneuver>,
    /// Wall-clock time of all simulations (s).
    pub wall_time_s: f64,
    /// Sum of the simulations' own times (s).
    pub simulation_time_s: f64,
    /// Threads the simulations ran on.
    pub threads: usize,
    /// Vehicles, in order.
    pub vehicles: Vec<StoredVehicle>,
}

impl Stored {
    /// The manoeuvre validity warnings of every vehicle's runs, read from the stored metrics
    /// ([`crate::maneuver::validity`]), each as `label — warning`.
    #[must_use]
    pub fn validity_warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        for v in &self.vehicles {
            for r in &v.runs {
                let list: Vec<(&str, f64)> = r
                    .metrics
                    .iter()
                    .map(|(k, x)| (k.as_str(), x.unwrap_or(f64::NAN)))
                    .collect();
                for w in crate::maneuver::validity::warnings(r.maneuver, &list) {
                    out.push(format!("{} — {w}", v.label));
                }
            }
        }
        out
    }

    /// Every metric left undefined (null) by a run that succeeded, with why
    /// ([`crate::maneuver::validity::undefined_reason`]), each as `label — maneuver.metric: why`.
    #[must_use]
    pub fn undefined_metrics(&self) -> Vec<String> {
        let mut out = Vec::new();
        for v in &self.vehicles {
            for r in v.runs.iter().filter(|r| r.error.is_none()) {
                for (k, _) in r.metrics.iter().filter(|(_, x)| x.is_none()) {
                    out.push(format!(
                        "{} — {}.{k}: {}",
                        v.label,
                        r.maneuver.name(),
                        crate::maneuver::validity::undefined_reason(r.maneuver, k)
                    ));
                }
            }
        }
        out
    }
}

/// The time-series columns of `traces.parquet` after `vehicle` (its index) and `maneuver`
/// (its name): SI units, angles in degrees.
pub const TRACE_COLUMNS: [&str; 9] = [
    "t_s",
    "servo_cmd_deg",
    "servo_deg",
    "fin_tip_y_m",
    "fin_angle_deg",
    "u_m_s",
    "x_m",
    "y_m",
    "psi_deg",
];
