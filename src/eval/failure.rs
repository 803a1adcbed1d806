//! Why an evaluation failed, as data: each class of failure carries what a user needs to act
//! on it, is stored tagged in the journal, and meets the failure policy the study declares
//! for its class.

use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// A failed evaluation. `vehicle` is the label of the vehicle in a study of several (empty
/// otherwise), `maneuver` the manoeuvre that failed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "class", rename_all = "snake_case", deny_unknown_fields)]
pub enum EvalFailure {
    /// The design does not make a valid vehicle (a value the model refuses).
    InvalidDesign {
        /// Label of the vehicle in a study of several; empty in a single-vehicle study.
        vehicle: String,
        /// The model's reason, naming the key and value.
        message: String,
    },
    /// The simulated state stopped being finite.
    Diverged {
        /// Label of the vehicle in a study of several; empty in a single-vehicle study.
        vehicle: String,
        /// Name of the manoeuvre whose simulation diverged (`step`, `surge`, `turn`, `zigzag`).
        maneuver: String,
        /// Simulation time of the first non-finite state (s).
        t_s: f64,
        /// The state that went non-finite.
        state: String,
        /// Its value, as printed (`NaN`, `inf`).
        value: String,
    },
    /// The evaluation passed the study's wall-clock limit per evaluation.
    TimeLimit {
        /// Label of the vehicle in a study of several; empty in a single-vehicle study.
        vehicle: String,
        /// Name of the manoeuvre still running at the limit (`step`, `surge`, `turn`, `zigzag`).
        maneuver: String,
        /// Simulation time reached (s).
        t_s: f64,
        /// The limit (s).
        limit_s: f64,
    },
    /// The manoeuvre ran but cannot give its metrics for this design (a turn that did not
    /// complete its circles, a zig-zag that never reached its switching heading).
    ManeuverFailed {
        /// Label of the vehicle in a study of several; empty in a single-vehicle study.
        vehicle: String,
        /// Name of the manoeuvre that gave no metrics (`step`, `surge`, `turn`, `zigzag`).
        maneuver: String,
        /// Why the manoeuvre's metrics are undefined for this design, for the user to read.
        message: String,
    },
    /// A metric an objective or constraint needs is not a finite number.
    MetricUndefined {
        /// The metric key.
        metric: String,
        /// Its value, as printed.
        value: String,
    },
    /// Any other failure of a problem that is not a vehicle simulation (analytic test
    /// functions, an identification's start cost).
    Other {
        /// What failed, for the user to read.
        message: String,
    },
}

/// The class of a failure: what a study's `on_failure` table is keyed by.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureClass {
    /// [`EvalFailure::InvalidDesign`].
    InvalidDesign,
    /// [`EvalFailure::Diverged`].
    Diverged,
    /// [`EvalFailure::TimeLimit`].
    TimeLimit,
    /// [`EvalFailure::ManeuverFailed`].
    ManeuverFailed,
    /// [`EvalFailure::MetricUndefined`].
    MetricUndefined,
    /// [`EvalFailure::Other`].
    Other,
}

impl EvalFailure {
    /// A simulation error of `maneuver` on vehicle `vehicle`, by its class.
    #[must_use]
    pub fn of_sim(vehicle: &str, maneuver: &str, e: &SimError) -> Self {
        let (vehicle, maneuver) = (vehicle.to_string(), maneuver.to_string());
        match e {
            SimError::NonFinite {
                t_s,
                channel,
                value,
            } => Self::Diverged {
                vehicle,
                maneuver,
                t_s: *t_s,
                state: (*channel).to_string(),
                value: value.to_string(),
            },
            SimError::TimeLimit { t_s, limit_s } => Self::TimeLimit {
                vehicle,
                maneuver,
                t_s: *t_s,
                limit_s: *limit_s,
            },
            SimError::Param(p) => Self::ManeuverFailed {
                vehicle,
                maneuver,
                message: p.to_string(),
            },
        }
    }

    /// The failure's class, by which the study's `on_failure` policy is looked up.
    #[must_use]
    pub fn class(&self) -> FailureClass {
        match self {
            Self::InvalidDesign { .. } => FailureClass::InvalidDesign,
            Self::Diverged { .. } => FailureClass::Diverged,
            Self::TimeLimit { .. } => FailureClass::TimeLimit,
            Self::ManeuverFailed { .. } => FailureClass::ManeuverFailed,
            Self::MetricUndefined { .. } => FailureClass::MetricUndefined,
            Self::Other { .. } => FailureClass::Other,
        }
    }
}

impl FailureClass {
    /// The class's name as study files and tables write it (`invalid_design`, `diverged`,
    /// `time_limit`, `maneuver_failed`, `metric_undefined`, `other`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::InvalidDesign => "invalid_design",
            Self::Diverged => "diverged",
            Self::TimeLimit => "time_limit",
            Self::ManeuverFailed => "maneuver_failed",
            Self::MetricUndefined => "metric_undefined",
            Self::Other => "other",
        }
    }
}

impl From<String> for EvalFailure {
    fn from(message: String) -> Self {
        Self::Other { message }
    }
}

impl std::fmt::Display for EvalFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let who = |v: &str| {
            if v.is_empty() {
                String::new()
            } else {
                format!("{v}: ")
            }
        };
        match self {
            Self::InvalidDesign { vehicle, message } => {
                write!(f, "{}invalid design: {message}", who(vehicle))
            }
            Self::Diverged {
                vehicle,
                maneuver,
                t_s,
                state,
                value,
            } => write!(
                f,
                "{}{maneuver}: simulation state became non-finite at t = {t_s:.4} s (state `{state}` = {value})",
                who(vehicle)
            ),
            Self::TimeLimit {
                vehicle,
                maneuver,
                t_s,
                limit_s,
            } => write!(
                f,
                "{}{maneuver}: simulation passed its wall-clock limit of {limit_s} s at t = {t_s:.2} s",
                who(vehicle)
            ),
            Self::ManeuverFailed {
                vehicle,
                maneuver,
                message,
            } => write!(f, "{}{maneuver}: {message}", who(vehicle)),
            Self::MetricUndefined { metric, value } => write!(f, "metric `{metric}` is {value}"),
            Self::Other { message } => f.write_str(message),
        }
    }
}

impl std::error::Error for EvalFailure {}

/// What a failed evaluation scores.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum FailurePolicy {
    /// Worse than every successful design: +∞ cost, infinite violation.
    #[default]
    Worst,
    /// The declared `failure_penalty` as its cost.
    Penalty,
    /// Stop the study with the failure's reason.
    Abort,
}

/// The failure policy of each class: `on_failure = "worst"` for all, or a table such as
/// `on_failure = { invalid_design = "worst", time_limit = "abort" }` (classes not named are
/// `worst`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct FailurePolicies {
    /// Policy for [`EvalFailure::InvalidDesign`] (default `worst`).
    #[serde(default)]
    pub invalid_design: FailurePolicy,
    /// Policy for [`EvalFailure::Diverged`] (default `worst`).
    #[serde(default)]
    pub diverged: FailurePolicy,
    /// The wall-clock limit per evaluation.
    #[serde(default)]
    pub time_limit: FailurePolicy,
    /// A manoeuvre that cannot give its metrics.
    #[serde(default)]
    pub maneuver_failed: FailurePolicy,
    /// A metric an objective or constraint needs is undefined.
    #[serde(default)]
    pub metric_undefined: FailurePolicy,
    /// Policy for [`EvalFailure::Other`] (default `worst`).
    #[serde(default)]
    pub other: FailurePolicy,
}

impl FailurePolicies {
    /// One policy for every class.
    #[must_use]
    pub fn all(p: FailurePolicy) -> Self {
        Self {
            invalid_design: p,
            diverged: p,
            time_limit: p,
            maneuver_failed: p,
            metric_undefined: p,
            other: p,
        }
    }

    /// The policy a failure meets.
    #[must_use]
    pub fn of(&self, f: &EvalFailure) -> FailurePolicy {
        match f.class() {
            FailureClass::InvalidDesign => self.invalid_design,
            FailureClass::Diverged => self.diverged,
            FailureClass::TimeLimit => self.time_limit,
            FailureClass::ManeuverFailed => self.maneuver_failed,
            FailureClass::MetricUndefined => self.metric_undefined,
            FailureClass::Other => self.other,
        }
    }

    /// Whether any class has this policy.
    #[must_use]
    pub fn any(&self, p: FailurePolicy) -> bool {
        [
            self.invalid_design,
            self.diverged,
            self.time_limit,
            self.maneuver_failed,
            self.metric_undefined,
            self.other,
        ]
        .contains(&p)
    }
}

/// `on_failure` as written: one policy, or one per class.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(untagged)]
pub enum OnFailure {
    /// The same policy for every class.
    All(FailurePolicy),
    /// A policy per class.
    PerClass(FailurePolicies),
}

impl<'de> Deserialize<'de> for OnFailure {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = OnFailure;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "\"worst\", \"penalty\", \"abort\", or a table of them by failure class",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<OnFailure, E> {
                FailurePolicy::deserialize(serde::de::value::StrDeserializer::<E>::new(v))
                    .map(OnFailure::All)
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, m: A) -> Result<OnFailure, A::Error> {
                FailurePolicies::deserialize(serde::de::value::MapAccessDeserializer::new(m))
                    .map(OnFailure::PerClass)
            }
        }
        d.deserialize_any(Visit)
    }
}

impl Default for OnFailure {
    fn default() -> Self {
        Self::All(FailurePolicy::Worst)
    }
}

impl OnFailure {
    /// The policy of every class.
    #[must_use]
    pub fn policies(&self) -> FailurePolicies {
        match self {
            Self::All(p) => FailurePolicies::all(*p),
            Self::PerClass(p) => *p,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_round_trip_through_the_journal_form() {
        let f = EvalFailure::of_sim(
            "tendon",
            "turn",
            &SimError::NonFinite {
                t_s: 1.5,
                channel: "u_m_s",
                value: f64::NAN,
            },
        );
        let json = serde_json::to_string(&f).unwrap();
        assert!(json.contains("\"class\":\"diverged\""), "{json}");
        let back: EvalFailure = serde_json::from_str(&json).unwrap();
        assert_eq!(back, f);
        assert_eq!(
            f.to_string(),
            "tendon: turn: simulation state became non-finite at t = 1.5000 s (state `u_m_s` = NaN)"
        );
    }

    #[test]
    fn each_class_meets_its_own_policy() {
        let p: OnFailure = toml::from_str::<toml::Table>("x = { time_limit = \"abort\" }").unwrap()
            ["x"]
            .clone()
            .try_into()
            .unwrap();
        let p = p.policies();
        let slow = EvalFailure::TimeLimit {
            vehicle: String::new(),
            maneuver: "turn".into(),
            t_s: 3.0,
            limit_s: 1.0,
        };
        let bad = EvalFailure::InvalidDesign {
            vehicle: String::new(),
            message: "m".into(),
        };
        assert_eq!(p.of(&slow), FailurePolicy::Abort);
        assert_eq!(p.of(&bad), FailurePolicy::Worst);
        let one: OnFailure = toml::Value::String("penalty".into()).try_into().unwrap();
        assert_eq!(one.policies(), FailurePolicies::all(FailurePolicy::Penalty));
    }
}
