//! The study's method: which optimiser or sampler, with its settings as a typed struct, and
//! what other code needs to know about it (multi-objective, which sensitivity it supports,
//! what kind of study it implies, whether it takes categorical variables).
//!
//! `[optimiser]` in a study file is `method = "<name>"` and that method's settings. Each
//! method's settings are a serde struct with unknown keys rejected; a key that is not a
//! setting of the method, or a value of the wrong type, is named by key, found by comparing
//! the table with the struct's field list (never by reading an error message).

use serde::{Deserialize, Serialize};

use super::spec::StudyKind;
use crate::optim::argmin_adapter::{
    NelderMead, NelderMeadSettings, ParticleSwarm, ParticleSwarmSettings,
};
use crate::optim::de::{DeSettings, DifferentialEvolution};
use crate::optim::doe::{Grid, LatinHypercube, Morris, Sobol};
use crate::optim::enumerate::Enumerate;
use crate::optim::nsga2::{Nsga2, Nsga2Settings};
use crate::optim::{Continuous, OptimError, Optimiser, Point, Space};

/// Largest population (or swarm) of a method: it is allocated before anything runs.
pub const MAX_POPULATION: usize = 100_000;

/// Latin hypercube sampling takes no settings.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct LatinHypercubeSettings {}

/// Settings of the Sobol' sequence.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SobolSettings {
    /// Apply a random digital shift (seeded from the study), keeping the low discrepancy.
    pub scramble: bool,
}

/// Settings of the full-factorial grid.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridSettings {
    /// Points on each real axis (an integer axis takes each of its values).
    pub points_per_axis: usize,
}

impl Default for GridSettings {
    fn default() -> Self {
        Self { points_per_axis: 5 }
    }
}

/// Settings of Morris's elementary-effects screening.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MorrisSettings {
    /// Levels of the grid each trajectory moves on.
    pub levels: usize,
}

impl Default for MorrisSettings {
    fn default() -> Self {
        Self { levels: 4 }
    }
}

/// The local method `enumerate` runs on the continuous variables for each combination of
/// the categorical ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InnerMethod {
    /// Nelder–Mead simplex.
    NelderMead,
}

/// Settings of `enumerate`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnumerateSettings {
    /// The inner local method.
    pub inner: InnerMethod,
    /// Initial simplex step of the inner Nelder–Mead (unit-cube fraction).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_step: Option<f64>,
    /// Stop when the simplex's cost standard deviation falls below this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd_tolerance: Option<f64>,
}

/// A study's method and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Method {
    /// Nelder–Mead simplex (argmin), continuous variables only.
    NelderMead(NelderMeadSettings),
    /// Particle swarm (argmin), continuous variables only.
    ParticleSwarm(ParticleSwarmSettings),
    /// Differential evolution, mixed variables.
    DifferentialEvolution(DeSettings),
    /// NSGA-II, several objectives at once.
    Nsga2(Nsga2Settings),
    /// A local method for every combination of the categorical variables.
    Enumerate(EnumerateSettings),
    /// Latin hypercube sample.
    LatinHypercube(LatinHypercubeSettings),
    /// Sobol' sequence.
    Sobol(SobolSettings),
    /// Full-factorial grid: every combination of evenly spaced values and levels per variable.
    Grid(GridSettings),
    /// Morris elementary-effects screening: one-at-a-time trajectories through the space.
    Morris(MorrisSettings),
}

impl std::fmt::Display for Method {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How a DOE ranks the sensitivity of a response to each variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SensitivityMethod {
    /// Morris's μ* and σ of the elementary effects.
    Morris,
    /// Standardised regression coefficients of a linear fit, with its R².
    Regression,
}

/// A method name and the field names of its settings.
type Entry = (&'static str, fn() -> &'static [&'static str]);

/// Every method, in the order they are listed to users.
#[rustfmt::skip]
const ENTRIES: [Entry; 9] = [
    ("nelder_mead", fields::<NelderMeadSettings>),
    ("particle_swarm", fields::<ParticleSwarmSettings>),
    ("differential_evolution", fields::<DeSettings>),
    ("nsga2", fields::<Nsga2Settings>),
    ("enumerate", fields::<EnumerateSettings>),
    ("latin_hypercube", fields::<LatinHypercubeSettings>),
    ("sobol", fields::<SobolSettings>),
    ("grid", fields::<GridSettings>),
    ("morris", fields::<MorrisSettings>),
];

/// The names of every method.
#[must_use]
pub fn names() -> Vec<&'static str> {
    ENTRIES.iter().map(|e| e.0).collect()
}

impl Method {
    /// Reads `[optimiser]`: `method = "<name>"` and that method's settings.
    ///
    /// # Errors
    /// [`OptimError::BadSetting`] naming the key: `method` when it is missing or unknown, a
    /// key that is not a setting of the method, or a setting whose value does not parse.
    pub fn from_table(table: &toml::Table) -> Result<Self, OptimError> {
        let bad = |key: &str, reason: String| OptimError::BadSetting {
            key: key.to_string(),
            reason,
        };
        let name = match table.get("method") {
            Some(toml::Value::String(m)) => m.as_str(),
            Some(other) => return Err(bad("method", format!("`{other}` is not a method name"))),
            None => {
                return Err(bad(
                    "method",
                    format!("missing; one of {}", names().join(", ")),
                ))
            }
        };
        let Some(entry) = ENTRIES.iter().find(|e| e.0 == name) else {
            return Err(bad(
                "method",
                format!("unknown method `{name}`; one of {}", names().join(", ")),
            ));
        };
        let known = (entry.1)();
        for key in table.keys().filter(|k| *k != "method") {
            if !known.contains(&key.as_str()) {
                return Err(bad(
                    key,
                    if known.is_empty() {
                        format!("`{name}` takes no settings")
                    } else {
                        format!(
                            "not a setting of `{name}`; its settings are {}",
                            known.join(", ")
                        )
                    },
                ));
            }
        }
        let parse = |t: toml::Table| toml::Value::Table(t).try_into::<Self>();
        parse(table.clone()).map_err(|e| {
            let reason = e.message().replace('\n', " ").trim().to_string();
            // The setting at fault: the first whose value does not parse on its own.
            let key = table
                .iter()
                .filter(|(k, _)| *k != "method")
                .find(|(k, v)| {
                    let mut one = toml::Table::new();
                    one.insert("method".into(), toml::Value::String(name.into()));
                    one.insert((*k).clone(), (*v).clone());
                    parse(one).is_err()
                })
                .map_or("method", |(k, _)| k.as_str());
            bad(key, reason)
        })
    }

    /// The method's name as a study file writes it.
    #[must_use]
    pub fn name(&self) -> &'static str {
        match self {
            Self::NelderMead(_) => "nelder_mead",
            Self::ParticleSwarm(_) => "particle_swarm",
            Self::DifferentialEvolution(_) => "differential_evolution",
            Self::Nsga2(_) => "nsga2",
            Self::Enumerate(_) => "enumerate",
            Self::LatinHypercube(_) => "latin_hypercube",
            Self::Sobol(_) => "sobol",
            Self::Grid(_) => "grid",
            Self::Morris(_) => "morris",
        }
    }

    /// The kind of study the method implies: an optimisation or a design of experiments.
    #[must_use]
    pub fn kind(&self) -> StudyKind {
        match self {
            Self::NelderMead(_)
            | Self::ParticleSwarm(_)
            | Self::DifferentialEvolution(_)
            | Self::Nsga2(_)
            | Self::Enumerate(_) => StudyKind::Optimise,
            Self::LatinHypercube(_) | Self::Sobol(_) | Self::Grid(_) | Self::Morris(_) => {
                StudyKind::Doe
            }
        }
    }

    /// Whether the method works on several objectives at once (a Pareto front), rather
    /// than on their weighted sum.
    #[must_use]
    pub fn is_multi_objective(&self) -> bool {
        matches!(self, Self::Nsga2(_))
    }

    /// How a DOE with this method ranks sensitivities (`None` for an optimiser).
    #[must_use]
    pub fn sensitivity(&self) -> Option<SensitivityMethod> {
        match self.kind() {
            StudyKind::Doe if matches!(self, Self::Morris(_)) => Some(SensitivityMethod::Morris),
            StudyKind::Doe => Some(SensitivityMethod::Regression),
            StudyKind::Optimise => None,
        }
    }

    /// Whether the method takes categorical and catalogue variables.
    #[must_use]
    pub fn takes_categorical(&self) -> bool {
        !matches!(
            self,
            Self::NelderMead(_) | Self::ParticleSwarm(_) | Self::Morris(_)
        )
    }

    /// Builds the optimiser on `space`, starting from `initial` where it uses a start.
    ///
    /// # Errors
    /// A setting out of range for this space, a budget beyond the limits, or a method that
    /// cannot handle the space.
    pub fn build(
        &self,
        space: &Space,
        initial: &Point,
        budget: usize,
        seed: u64,
    ) -> Result<Box<dyn Optimiser>, OptimError> {
        if budget > crate::error::limits::MAX_BUDGET {
            return Err(OptimError::Setting {
                key: "budget",
                value: budget.to_string(),
                reason: format!(
                    "at most {} evaluations per run",
                    crate::error::limits::MAX_BUDGET
                ),
            });
        }
        // Nelder–Mead and the particle swarm refuse categorical genes themselves, pointing to
        // `enumerate`.
        if matches!(self, Self::Morris(_)) && !space.categorical.is_empty() {
            return Err(OptimError::Unsupported {
                method: self.name(),
                what: "categorical or catalogue variables".into(),
            });
        }
        // A population is allocated (and its first generation asked) before anything runs.
        let cap = |key: &'static str, n: usize| -> Result<(), OptimError> {
            if n > MAX_POPULATION {
                return Err(OptimError::Setting {
                    key,
                    value: n.to_string(),
                    reason: format!("at most {MAX_POPULATION}"),
                });
            }
            Ok(())
        };
        let space = space.clone();
        Ok(match self {
            Self::NelderMead(s) => Box::new(NelderMead::new(&space, initial, s, budget)?),
            Self::ParticleSwarm(s) => {
                cap("particles", s.particles)?;
                Box::new(ParticleSwarm::new(&space, s, budget, seed)?)
            }
            Self::DifferentialEvolution(s) => {
                cap("population", s.population)?;
                Box::new(
                    DifferentialEvolution::new(space, s.clone(), budget, seed)?
                        .with_initial(initial.clone()),
                )
            }
            Self::Nsga2(s) => {
                cap("population", s.population)?;
                Box::new(Nsga2::new(space, s.clone(), budget, seed)?.with_initial(initial.clone()))
            }
            Self::Enumerate(e) => {
                let InnerMethod::NelderMead = e.inner;
                let mut nm = NelderMeadSettings::default();
                if let Some(x) = e.initial_step {
                    nm.initial_step = x;
                }
                if let Some(x) = e.sd_tolerance {
                    nm.sd_tolerance = x;
                }
                let start = Point::continuous(initial.unit.clone());
                let factory =
                    move |sub: &Space, b: usize| -> Result<Box<dyn Optimiser>, OptimError> {
                        Ok(Box::new(NelderMead::new(sub, &start, &nm, b)?))
                    };
                Box::new(Enumerate::new(&space, budget, &factory)?)
            }
            Self::LatinHypercube(_) => Box::new(LatinHypercube::new(space, budget, seed)?),
            Self::Sobol(s) => Box::new(Sobol::new(space, budget, seed, s.scramble)?),
            Self::Grid(s) => {
                let per = s.points_per_axis;
                let size: usize = space
                    .continuous
                    .iter()
                    .map(|c| match c {
                        Continuous::Real => per,
                        Continuous::Integer(k) => *k,
                    })
                    .chain(space.categorical.iter().copied())
                    .try_fold(1usize, usize::checked_mul)
                    .unwrap_or(usize::MAX);
                if size > budget {
                    return Err(OptimError::Setting {
                        key: "budget",
                        value: budget.to_string(),
                        reason: if size == usize::MAX {
                            "the grid has more points than can be counted; lower points_per_axis"
                                .into()
                        } else {
                            format!(
                                "the grid has {size} points; raise the budget or lower points_per_axis"
                            )
                        },
                    });
                }
                Box::new(Grid::new(space, per)?)
            }
            Self::Morris(s) => {
                let n = space.n_continuous();
                let trajectories = budget / (n + 1);
                if trajectories < 2 {
                    return Err(OptimError::Setting {
                        key: "budget",
                        value: budget.to_string(),
                        reason: format!(
                            "Morris needs at least 2 trajectories of n + 1 = {} points",
                            n + 1
                        ),
                    });
                }
                Box::new(Morris::new(space, trajectories, s.levels, seed)?)
            }
        })
    }
}

/// The field names of a settings struct, as serde sees them: a deserializer that records
/// what `deserialize_struct` is asked for and then stops.
fn fields<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    struct Probe<'a>(&'a mut &'static [&'static str]);
    #[derive(Debug)]
    struct Stop;
    impl std::fmt::Display for Stop {
        fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("probe")
        }
    }
    impl std::error::Error for Stop {}
    impl serde::de::Error for Stop {
        fn custom<M: std::fmt::Display>(_: M) -> Self {
            Stop
        }
    }
    impl<'de> serde::Deserializer<'de> for Probe<'_> {
        type Error = Stop;
        fn deserialize_any<V: serde::de::Visitor<'de>>(self, _: V) -> Result<V::Value, Stop> {
            Err(Stop)
        }
        fn deserialize_struct<V: serde::de::Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Stop> {
            *self.0 = fields;
            Err(Stop)
        }
        serde::forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
            option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
            ignored_any
        }
    }
    let mut out: &'static [&'static str] = &[];
    let _ = T::deserialize(Probe(&mut out));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(text: &str) -> toml::Table {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn every_method_reads_its_own_settings_and_no_other() {
        for name in names() {
            let m = Method::from_table(&table(&format!(
                "method = \"{name}\"{}",
                if name == "enumerate" {
                    "\ninner = \"nelder_mead\""
                } else {
                    ""
                }
            )))
            .unwrap();
            assert_eq!(m.name(), name);
        }
        let m = Method::from_table(&table("method = \"grid\"\npoints_per_axis = 3")).unwrap();
        assert_eq!(m, Method::Grid(GridSettings { points_per_axis: 3 }));
        let e = Method::from_table(&table("method = \"grid\"\nscramble = true")).unwrap_err();
        assert!(
            matches!(&e, OptimError::BadSetting { key, reason } if key == "scramble" && reason.contains("points_per_axis")),
            "{e}"
        );
    }

    #[test]
    fn a_mistyped_setting_is_named_by_key() {
        let e = Method::from_table(&table(
            "method = \"differential_evolution\"\npopulation = \"many\"",
        ))
        .unwrap_err();
        assert!(
            matches!(&e, OptimError::BadSetting { key, .. } if key == "population"),
            "{e}"
        );
        let e = Method::from_table(&table("method = \"simulated_annealing\"")).unwrap_err();
        assert!(matches!(&e, OptimError::BadSetting { key, .. } if key == "method"));
    }

    #[test]
    fn capabilities_follow_the_method() {
        let nsga = Method::from_table(&table("method = \"nsga2\"")).unwrap();
        assert!(nsga.is_multi_objective());
        assert_eq!(nsga.kind(), StudyKind::Optimise);
        assert_eq!(nsga.sensitivity(), None);
        let morris = Method::from_table(&table("method = \"morris\"")).unwrap();
        assert_eq!(morris.sensitivity(), Some(SensitivityMethod::Morris));
        assert!(!morris.takes_categorical());
        let sobol = Method::from_table(&table("method = \"sobol\"")).unwrap();
        assert_eq!(sobol.sensitivity(), Some(SensitivityMethod::Regression));
    }
}
