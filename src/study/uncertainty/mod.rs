//! Uncertain parameters (`[uncertainty]` of a comparison file): which vehicle-file values are
//! not known, how each is distributed, and the seeded sample that every design and vehicle of
//! a run shares (docs/model.md §12).
//!
//! - **What is uncertain.** Each `[[uncertainty.parameters]]` entry names a key or a pattern
//!   (`hull.*`, `*`; a pattern takes only the keys tagged as `tags` says, by default the
//!   estimates `E`, that state a range, less those matching `exclude`). Its distribution is `uniform` over the stated range
//!   (or a `range` inside it), or `normal` with a stated `sd` about the file's value (or
//!   `mean`), truncated to the stated range. Each `[[uncertainty.fitted]]` entry takes the
//!   multivariate normal of a finished identification: its estimates and the covariance of
//!   its `summary.json`, each value clamped to its key's stated range; a parameter whose
//!   headline interval is wider than its linearised one (a misfit) is widened by that ratio.
//! - **Shared by construction.** A hull key (`hull.*`) of vehicles that include the same hull
//!   file, and an environment key (`environment.*`), are one parameter: a sample gives every
//!   such vehicle the same value. Every other key is a parameter of each vehicle that has it
//!   (two servos' resistances are two unknowns), or of the one `vehicle` names.
//! - **The sample.** `samples` points of a Sobol' sequence with a seeded digital shift (or a
//!   seeded Latin hypercube), one dimension per parameter, mapped through each distribution's
//!   quantile function ([`Uncertainty::sample`]). The sample is a function of the `[uncertainty]` table
//!   alone, so two designs, two vehicles or two runs see the same values (common random
//!   numbers), whatever the thread count.

mod sample;

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::{Assignment, KeyPath, ValueKind, VehicleSpec};
use crate::provenance::Tag;
pub use sample::{Sample, MAX_SAMPLES};

/// `[uncertainty]` as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertaintyFile {
    /// Number of samples (each a full set of the uncertain values).
    pub samples: usize,
    /// How the unit hypercube is sampled.
    #[serde(default)]
    pub sampler: SamplerKind,
    /// Seed of the Sobol' digital shift or the Latin hypercube.
    pub seed: u64,
    /// The uncertain keys and their distributions.
    #[serde(default)]
    pub parameters: Vec<ParameterFile>,
    /// Finished identifications whose estimates are uncertain as their covariance says.
    #[serde(default)]
    pub fitted: Vec<FittedFile>,
}

/// How the unit hypercube is sampled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SamplerKind {
    /// Sobol' points with a seeded random digital shift (randomised quasi-Monte Carlo).
    #[default]
    Sobol,
    /// A seeded Latin hypercube (McKay, Beckman & Conover 1979).
    #[serde(alias = "lhs")]
    LatinHypercube,
}

/// The shape of one parameter's distribution as written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DistributionKind {
    /// Uniform over the stated range (or `range`).
    #[default]
    Uniform,
    /// Normal with `sd` about the file's value (or `mean`), truncated to the stated range.
    Normal,
}

/// One `[[uncertainty.parameters]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterFile {
    /// A vehicle-file key path, or a pattern in which `*` stands for any text (`hull.*`).
    pub key: String,
    /// The distribution (default uniform).
    #[serde(default)]
    pub distribution: DistributionKind,
    /// Uniform: the interval, inside the stated range (default: the stated range).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 2]>,
    /// Normal: the standard deviation, in the key's units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sd: Option<f64>,
    /// Normal: the mean (default: the vehicle file's value).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// A pattern takes keys with these tags only (default `["E"]`, the estimates).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tags: Option<Vec<Tag>>,
    /// A pattern leaves out the keys that match any of these patterns.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude: Vec<String>,
    /// Only this vehicle's value (by label); not for shared (hull, environment) keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
}

/// One `[[uncertainty.fitted]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FittedFile {
    /// The identification's output folder (relative to the file that names it).
    pub folder: String,
    /// Only this vehicle's values (by label); default every vehicle that has the keys.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vehicle: Option<String>,
}

/// A resolved distribution, in the key's file units.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on `[lo, hi]`.
    Uniform {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
    },
    /// Normal (`mean`, `sd`) truncated to `[lo, hi]` (infinite ends: no truncation).
    Normal {
        /// Mean of the untruncated normal.
        mean: f64,
        /// Its standard deviation.
        sd: f64,
        /// Lower truncation point.
        lo: f64,
        /// Upper truncation point.
        hi: f64,
    },
    /// Component `index` of the multivariate normal of fitted group `group`.
    Fitted {
        /// Index into [`Uncertainty::groups`].
        group: usize,
        /// Position of this parameter in the group.
        index: usize,
    },
}

/// One uncertain parameter: a key of one or more vehicles with one distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// The key path.
    pub key: String,
    /// The vehicles (indices) whose key it sets.
    pub vehicles: Vec<usize>,
    /// The name in tables: the key, with the vehicle's label in brackets when the key is
    /// one vehicle's of several that have it.
    pub name: String,
    /// The value the vehicle files give it.
    pub nominal: f64,
    /// Its distribution.
    pub distribution: Distribution,
    /// The key's stated range (samples stay inside it).
    pub range: Option<(f64, f64)>,
    /// The key's tag.
    pub tag: Option<Tag>,
    key_paths: Vec<KeyPath>,
}

/// The multivariate normal of a finished identification.
#[derive(Debug, Clone, PartialEq)]
pub struct FittedGroup {
    /// The identification's output folder, as written.
    pub folder: String,
    /// The estimates, in the fit's parameter order.
    pub mean: Vec<f64>,
    /// Lower Cholesky factor of the covariance, row-major.
    pub cholesky: Vec<Vec<f64>>,
    /// The [`Uncertainty::parameters`] index of each component.
    pub members: Vec<usize>,
}

/// The resolved `[uncertainty]`: the parameters, their distributions and the sampler.
#[derive(Debug, Clone, PartialEq)]
pub struct Uncertainty {
    /// Number of samples.
    pub samples: usize,
    /// The sampler.
    pub sampler: SamplerKind,
    /// Its seed.
    pub seed: u64,
    /// The uncertain parameters, one sample dimension each.
    pub parameters: Vec<Parameter>,
    /// The identifications' multivariate normals.
    pub groups: Vec<FittedGroup>,
}

/// One vehicle as the resolution sees it.
#[derive(Debug, Clone, Copy)]
pub struct VehicleRef<'a> {
    /// Its label.
    pub label: &'a str,
    /// Its spec (the file with any sets applied).
    pub spec: &'a VehicleSpec,
}

/// Whether `text` matches `pattern`, in which `*` stands for any text (dots included).
#[must_use]
pub fn matches_pattern(pattern: &str, text: &str) -> bool {
    let parts: Vec<&str> = pattern.split('*').collect();
    if parts.len() == 1 {
        return pattern == text;
    }
    let (first, last) = (parts[0], parts[parts.len() - 1]);
    if !text.starts_with(first) || text.len() < first.len() + last.len() || !text.ends_with(last) {
        return false;
    }
    let mut rest = &text[first.len()..text.len() - last.len()];
    for mid in &parts[1..parts.len() - 1] {
        match rest.find(mid) {
            Some(i) => rest = &rest[i + mid.len()..],
            None => return false,
        }
    }
    true
}

/// Whether a key is shared by construction between vehicles (the water, and the hull when
/// they include the same hull file).
fn shared_key(key: &str, a: &VehicleSpec, b: &VehicleSpec) -> bool {
    key.starts_with("environment.")
        || (key.starts_with("hull.") && a.hull_file().is_some() && a.hull_file() == b.hull_file())
}

/// The numeric (float) value of `key` in `spec`.
fn number(spec: &VehicleSpec, key: &str) -> Option<f64> {
    match spec.value(key) {
        Some(toml::Value::Float(x)) => Some(*x),
        _ => None,
    }
}

/// The float keys of a spec (the candidates of a pattern).
fn float_keys(spec: &VehicleSpec) -> Vec<String> {
    crate::config::leaves(spec.tree())
        .into_iter()
        .filter(|(_, v)| matches!(v, toml::Value::Float(_)))
        .map(|(k, _)| k)
        .collect()
}

fn shown(x: f64) -> String {
    crate::config::format_f64(x)
}

impl Uncertainty {
    /// Resolves `file` against the vehicles: expands the patterns, groups shared keys,
    /// checks every distribution against the stated ranges, and reads the fitted folders
    /// (relative to `base`).
    ///
    /// # Errors
    /// A one-line reason naming the entry (`uncertainty.parameters[2]`), its key and value.
    pub fn resolve(
        file: &UncertaintyFile,
        base: &Path,
        vehicles: &[VehicleRef<'_>],
    ) -> Result<Self, String> {
        if file.samples == 0 || file.samples > MAX_SAMPLES {
            return Err(format!(
                "`uncertainty.samples = {}`: give 1 to {MAX_SAMPLES}",
                file.samples
            ));
        }
        let mut out = Self {
            samples: file.samples,
            sampler: file.sampler,
            seed: file.seed,
            parameters: Vec::new(),
            groups: Vec::new(),
        };
        for (i, p) in file.parameters.iter().enumerate() {
            out.add_entry(&format!("uncertainty.parameters[{i}]"), p, vehicles)?;
        }
        for (i, f) in file.fitted.iter().enumerate() {
            out.add_fitted(&format!("uncertainty.fitted[{i}]"), f, base, vehicles)?;
        }
        if out.parameters.is_empty() {
            return Err(
                "`[uncertainty]` names no uncertain parameter: add `[[uncertainty.parameters]]` or `[[uncertainty.fitted]]` entries".into(),
            );
        }
        let dims = out.parameters.len();
        if out.sampler == SamplerKind::Sobol && dims > crate::optim::doe::SOBOL_MAX_DIMENSIONS {
            return Err(format!(
                "`uncertainty.sampler = \"sobol\"`: {dims} uncertain parameters, more than the {} dimensions of the embedded Sobol' direction numbers; use `sampler = \"latin_hypercube\"`",
                crate::optim::doe::SOBOL_MAX_DIMENSIONS
            ));
        }
        Ok(out)
    }

    /// The vehicles an entry applies to: the one it names, else all.
    fn chosen(
        at: &str,
        vehicle: Option<&String>,
        vehicles: &[VehicleRef<'_>],
    ) -> Result<Vec<usize>, String> {
        match vehicle {
            None => Ok((0..vehicles.len()).collect()),
            Some(l) => vehicles
                .iter()
                .position(|v| v.label == l)
                .map(|i| vec![i])
                .ok_or_else(|| {
                    format!(
                        "`{at}.vehicle = \"{}\"`: no vehicle has that label (labels: {})",
                        crate::error::shown(l),
                        vehicles
                            .iter()
                            .map(|v| format!("\"{}\"", v.label))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                }),
        }
    }

    /// Groups the vehicles (of `among`) that have `key` into parameters: the vehicles that
    /// share it by construction form one group, every other vehicle its own.
    fn groups_of(key: &str, among: &[usize], vehicles: &[VehicleRef<'_>]) -> Vec<Vec<usize>> {
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for &i in among {
            if number(vehicles[i].spec, key).is_none() {
                continue;
            }
            match groups
                .iter_mut()
                .find(|g| shared_key(key, vehicles[g[0]].spec, vehicles[i].spec))
            {
                Some(g) => g.push(i),
                None => groups.push(vec![i]),
            }
        }
        groups
    }

    /// Adds one parameter for `key` in the vehicles `group`, checking that they agree on its
    /// value and range, and that no earlier entry made it uncertain.
    fn push(
        &mut self,
        at: &str,
        key: &str,
        group: Vec<usize>,
        vehicles: &[VehicleRef<'_>],
        distribution: impl FnOnce(f64, Option<(f64, f64)>) -> Result<Distribution, String>,
    ) -> Result<(), String> {
        let first = vehicles[group[0]].spec;
        let nominal = number(first, key).unwrap_or(f64::NAN);
        let annotation = first.annotations().iter().find(|a| a.key == key);
        let range = annotation.and_then(|a| a.range);
        for &j in &group[1..] {
            let other = number(vehicles[j].spec, key).unwrap_or(f64::NAN);
            if other.to_bits() != nominal.to_bits() {
                return Err(format!(
                    "`{at}`: `{key}` is shared by vehicles \"{}\" and \"{}\" but is {} in one and {} in the other: a shared value must be one value (set it once for the comparison)",
                    vehicles[group[0]].label,
                    vehicles[j].label,
                    shown(nominal),
                    shown(other)
                ));
            }
        }
        if let Some(p) = self
            .parameters
            .iter()
            .find(|p| p.key == key && p.vehicles.iter().any(|v| group.contains(v)))
        {
            return Err(format!(
                "`{at}`: `{}` is already uncertain by an earlier entry: give each key one distribution",
                p.name
            ));
        }
        let key_paths = group
            .iter()
            .map(|&i| vehicles[i].spec.key_path(key))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("`{at}`: {e}"))?;
        if key_paths.iter().any(|k| k.kind() != ValueKind::Float) {
            return Err(format!("`{at}`: `{key}` is not a real number"));
        }
        let distribution = distribution(nominal, range).map_err(|e| format!("`{at}`: {e}"))?;
        let others_have = vehicles
            .iter()
            .enumerate()
            .any(|(i, v)| !group.contains(&i) && number(v.spec, key).is_some());
        let name = if others_have && group.len() == 1 {
            format!("{key} [{}]", vehicles[group[0]].label)
        } else {
            key.to_string()
        };
        self.parameters.push(Parameter {
            key: key.to_string(),
            vehicles: group,
            name,
            nominal,
            distribution,
            range,
            tag: annotation.and_then(|a| a.tag),
            key_paths,
        });
        Ok(())
    }

    fn add_entry(
        &mut self,
        at: &str,
        p: &ParameterFile,
        vehicles: &[VehicleRef<'_>],
    ) -> Result<(), String> {
        let among = Self::chosen(at, p.vehicle.as_ref(), vehicles)?;
        let is_pattern = p.key.contains('*');
        let keys: Vec<String> = if is_pattern {
            let tags = p.tags.clone().unwrap_or_else(|| vec![Tag::Estimate]);
            let mut keys: Vec<String> = Vec::new();
            for &i in &among {
                let spec = vehicles[i].spec;
                for k in float_keys(spec) {
                    let a = spec.annotations().iter().find(|a| a.key == k);
                    let tagged = a.and_then(|a| a.tag).is_some_and(|t| tags.contains(&t));
                    let ranged = a.and_then(|a| a.range).is_some();
                    let needs_range = p.distribution == DistributionKind::Uniform;
                    let excluded = p.exclude.iter().any(|x| matches_pattern(x, &k));
                    if matches_pattern(&p.key, &k)
                        && !excluded
                        && tagged
                        && (ranged || !needs_range)
                        && !keys.contains(&k)
                    {
                        keys.push(k);
                    }
                }
            }
            if keys.is_empty() {
                return Err(format!(
                    "`{at}.key = \"{}\"`: the pattern matches no real-valued key tagged {} with a stated range",
                    crate::error::shown(&p.key),
                    tags.iter().map(|t| t.letter()).collect::<Vec<_>>().join("/")
                ));
            }
            keys.sort();
            keys
        } else {
            if p.tags.is_some() || !p.exclude.is_empty() {
                return Err(format!(
                    "`{at}`: only a pattern (`*`) takes `tags` and `exclude`"
                ));
            }
            vec![p.key.clone()]
        };
        if is_pattern && (p.range.is_some() || p.mean.is_some()) {
            return Err(format!(
                "`{at}`: `range` and `mean` are one key's; a pattern takes each key's own"
            ));
        }
        for key in keys {
            let groups = Self::groups_of(&key, &among, vehicles);
            if groups.is_empty() {
                let candidates: Vec<String> = among
                    .iter()
                    .flat_map(|&i| float_keys(vehicles[i].spec))
                    .collect();
                let near = crate::names::closest(&key, candidates.iter().map(String::as_str));
                return Err(format!(
                    "`{at}.key = \"{}\"`: no vehicle {}has a real-valued key of that name{}",
                    crate::error::shown(&key),
                    p.vehicle
                        .as_ref()
                        .map_or_else(String::new, |l| format!("\"{l}\" ")),
                    crate::names::did_you_mean(&near)
                ));
            }
            if p.vehicle.is_some() {
                let shared = (0..vehicles.len()).any(|j| {
                    j != among[0]
                        && number(vehicles[j].spec, &key).is_some()
                        && shared_key(&key, vehicles[among[0]].spec, vehicles[j].spec)
                });
                if shared {
                    return Err(format!(
                        "`{at}.vehicle`: `{key}` is shared by construction (the hull file or the water) and takes one value for every vehicle; drop `vehicle`"
                    ));
                }
            }
            for group in groups {
                let p = p.clone();
                let key2 = key.clone();
                self.push(at, &key, group, vehicles, move |nominal, range| {
                    distribution_of(&p, &key2, nominal, range)
                })?;
            }
        }
        Ok(())
    }

    fn add_fitted(
        &mut self,
        at: &str,
        f: &FittedFile,
        base: &Path,
        vehicles: &[VehicleRef<'_>],
    ) -> Result<(), String> {
        let among = Self::chosen(at, f.vehicle.as_ref(), vehicles)?;
        let folder = base.join(&f.folder);
        let summary = read_fit(&folder).map_err(|e| format!("`{at}.folder`: {e}"))?;
        let k = summary.parameters.len();
        // The stored covariance; a folder written before it was stored gives SE·R·SE.
        let cov: Vec<Vec<f64>> = if summary.covariance.len() == k {
            summary.covariance.clone()
        } else {
            let se: Vec<f64> = summary.parameters.iter().map(|p| p.std_err).collect();
            let r = |i: usize, j: usize| {
                summary
                    .correlation
                    .get(i)
                    .and_then(|row| row.get(j))
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            (0..k)
                .map(|i| {
                    (0..k)
                        .map(|j| se[i] * se[j] * if i == j { 1.0 } else { r(i, j) })
                        .collect()
                })
                .collect()
        };
        // Where the headline interval is wider than the linearised one (a misfit: it includes
        // model error, docs/model.md §10.7), the parameter's spread is widened by the same
        // factor, its correlations kept, so the model error is carried into the sample.
        let widen: Vec<f64> = summary
            .parameters
            .iter()
            .map(|p| {
                let lin = p.ci95[1] - p.ci95[0];
                let head = p.headline_ci95[1] - p.headline_ci95[0];
                if head.is_finite() && lin > 0.0 && head > lin {
                    head / lin
                } else {
                    1.0
                }
            })
            .collect();
        let cov: Vec<Vec<f64>> = cov
            .iter()
            .enumerate()
            .map(|(i, row)| {
                row.iter()
                    .enumerate()
                    .map(|(j, c)| c * widen[i] * widen.get(j).copied().unwrap_or(1.0))
                    .collect()
            })
            .collect();
        let cholesky = cholesky(&cov).ok_or_else(|| {
            format!(
                "`{at}.folder`: {}: the fit's covariance is not positive definite (a parameter with a NaN or zero standard error): it cannot be sampled",
                display(&folder)
            )
        })?;
        let group = self.groups.len();
        let mut members = Vec::new();
        for (index, p) in summary.parameters.iter().enumerate() {
            let groups = Self::groups_of(&p.key, &among, vehicles);
            if groups.is_empty() {
                return Err(format!(
                    "`{at}.folder`: the fit's parameter `{}` is no real-valued key of the vehicles",
                    p.key
                ));
            }
            for g in groups {
                members.push(self.parameters.len());
                self.push(at, &p.key, g, vehicles, |_, _| {
                    Ok(Distribution::Fitted { group, index })
                })?;
            }
        }
        // A fitted key that several vehicles have without sharing it is a parameter of each,
        // and each takes the same draw: the fit estimated one value.
        self.groups.push(FittedGroup {
            folder: f.folder.clone(),
            mean: summary.parameters.iter().map(|p| p.estimate).collect(),
            cholesky,
            members,
        });
        Ok(())
    }

    /// Parameter `i`'s distribution in words, for tables: `uniform [0.05, 0.25]`,
    /// `normal 0.5 ± 0.1, cut to [0.5, 1]`, `fit reports/fit_surge: 0.9 ± 0.005`.
    #[must_use]
    pub fn describe(&self, i: usize) -> String {
        let f = |x: f64| crate::display::value(x);
        match self.parameters[i].distribution {
            Distribution::Uniform { lo, hi } => format!("uniform [{}, {}]", f(lo), f(hi)),
            Distribution::Normal { mean, sd, lo, hi } => {
                let cut = if lo.is_finite() || hi.is_finite() {
                    format!(", cut to [{}, {}]", f(lo), f(hi))
                } else {
                    String::new()
                };
                format!("normal {} ± {}{cut}", f(mean), f(sd))
            }
            Distribution::Fitted { group, index } => {
                let g = &self.groups[group];
                let se = g.cholesky[index].iter().map(|l| l * l).sum::<f64>().sqrt();
                format!(
                    "fit {}: {} ± {} (SE, correlated)",
                    g.folder,
                    f(g.mean[index]),
                    f(se)
                )
            }
        }
    }

    /// The number of sample dimensions (one per parameter).
    #[must_use]
    pub fn dimensions(&self) -> usize {
        self.parameters.len()
    }

    /// The assignments that give vehicle `vehicle` the values `values` (one per parameter,
    /// from [`Sample::values`]).
    ///
    /// # Errors
    /// A value the key refuses (not expected: values are finite reals).
    pub fn assignments(&self, vehicle: usize, values: &[f64]) -> Result<Vec<Assignment>, String> {
        let mut out = Vec::new();
        for (p, &x) in self.parameters.iter().zip(values) {
            if let Some(j) = p.vehicles.iter().position(|&v| v == vehicle) {
                out.push(Assignment::number(&p.key_paths[j], x)?);
            }
        }
        Ok(out)
    }
}

/// The distribution of one key of an entry.
fn distribution_of(
    p: &ParameterFile,
    key: &str,
    nominal: f64,
    range: Option<(f64, f64)>,
) -> Result<Distribution, String> {
    let inside = |lo: f64, hi: f64| range.is_none_or(|(a, b)| lo >= a && hi <= b);
    match p.distribution {
        DistributionKind::Uniform => {
            if p.sd.is_some() || p.mean.is_some() {
                return Err("`sd` and `mean` are a normal distribution's".into());
            }
            let (lo, hi) = match (p.range, range) {
                (Some([lo, hi]), _) => (lo, hi),
                (None, Some(r)) => r,
                (None, None) => {
                    return Err(format!(
                    "`{key}` states no range: give `range = [lo, hi]` for a uniform distribution"
                ))
                }
            };
            if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                return Err(format!(
                    "`range = [{}, {}]`: give finite ends, low first",
                    shown(lo),
                    shown(hi)
                ));
            }
            if !inside(lo, hi) {
                let (a, b) = range.unwrap_or((lo, hi));
                return Err(format!(
                    "`range = [{}, {}]` leaves the stated range [{}, {}] of `{key}`",
                    shown(lo),
                    shown(hi),
                    shown(a),
                    shown(b)
                ));
            }
            Ok(Distribution::Uniform { lo, hi })
        }
        DistributionKind::Normal => {
            if p.range.is_some() {
                return Err(
                    "`range` is a uniform distribution's; a normal one is truncated to the stated range"
                        .into(),
                );
            }
            let sd =
                p.sd.ok_or_else(|| format!("`{key}`: a normal distribution needs `sd`"))?;
            if !(sd.is_finite() && sd > 0.0) {
                return Err(format!("`sd = {}`: give a positive number", shown(sd)));
            }
            let mean = p.mean.unwrap_or(nominal);
            let (lo, hi) = range.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
            if !mean.is_finite() || mean < lo || mean > hi {
                return Err(format!(
                    "`mean = {}` leaves the stated range [{}, {}] of `{key}`",
                    shown(mean),
                    shown(lo),
                    shown(hi)
                ));
            }
            Ok(Distribution::Normal { mean, sd, lo, hi })
        }
    }
}

/// Lower Cholesky factor of a symmetric matrix (`None` unless positive definite).
fn cholesky(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| a[i][j]);
    if m.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let l = nalgebra::Cholesky::new(m)?.l();
    Some(
        (0..n)
            .map(|i| (0..n).map(|j| l[(i, j)]).collect())
            .collect(),
    )
}

fn display(p: &Path) -> String {
    crate::study::comparison::display_path(p)
}

/// Reads a finished identification's `summary.json`.
fn read_fit(folder: &Path) -> Result<crate::ident::IdentSummary, String> {
    let path: PathBuf = folder.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        format!(
            "{}: {e}; run the identification first (`robosalmon run <its study file> --out {}`)",
            display(&path),
            display(folder)
        )
    })?;
    let s: crate::ident::IdentSummary = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not an identification's summary ({e})", display(&path)))?;
    if s.kind != "identify" {
        return Err(format!(
            "{}: `kind` is \"{}\", not an identification's",
            display(&path),
            s.kind
        ));
    }
    Ok(s)
}

#[cfg(test)]
mod tests;
