//! The design space of a study in one place: the variables, how a point of the optimiser's
//! unit cube decodes into their values and back, the starting point, and the typed
//! assignments each design makes on each vehicle.
//!
//! A point has one coordinate in [0, 1] per continuous variable (real or integer) and one
//! level per categorical or catalogue variable, each in file order. Decoding is
//! - real: `lower + u (upper − lower)`, or `lower (upper / lower)^u` on a log scale;
//! - integer: the `⌊u n⌋`-th of the `n` whole numbers in `[lower, upper]`;
//! - categorical, catalogue: the level's value, or the catalogue row's values.
//!
//! and [`DesignSpace::encode`] is its inverse (an integer encodes to the middle of its cell).
//! Every key a variable sets was checked against each vehicle's spec when the study loaded,
//! so building a design's vehicle cannot meet an unknown key.

use std::collections::BTreeMap;

use crate::config::{Assignment, KeyPath, ValueKind, VehicleSpec};
use crate::eval::DesignKey;
use crate::optim::{Continuous, Point, Space};

/// A design variable, compiled from the study file.
#[derive(Debug, Clone, PartialEq)]
pub enum Variable {
    /// A real number between two bounds.
    Real {
        /// The name results use (the key unless the file names it).
        name: String,
        /// The vehicle key it sets.
        key: String,
        /// Lower bound (in the key's unit).
        lower: f64,
        /// Upper bound (in the key's unit).
        upper: f64,
        /// Searched on a log scale (both bounds > 0).
        log: bool,
    },
    /// A whole number between two bounds, both included.
    Integer {
        /// The name results use.
        name: String,
        /// The vehicle key it sets.
        key: String,
        /// Smallest value the variable takes (included).
        lower: i64,
        /// Largest value the variable takes (included).
        upper: i64,
    },
    /// One of listed values (any TOML value of the key's kind).
    Categorical {
        /// The name results use.
        name: String,
        /// The vehicle key it sets.
        key: String,
        /// The values, in file order (the levels).
        values: Vec<toml::Value>,
    },
    /// A row of a component catalogue (× a gear ratio), setting several keys at once.
    Catalogue {
        /// The name results use.
        name: String,
        /// The label of each level (`RS-540 × 11`).
        labels: Vec<String>,
        /// The vehicle values each level sets.
        sets: Vec<Vec<(String, f64)>>,
        /// The numeric catalogue cells of each level (for `max_column` constraints).
        columns: Vec<BTreeMap<String, f64>>,
    },
}

impl Variable {
    /// The name results use.
    #[must_use]
    pub fn name(&self) -> &str {
        match self {
            Variable::Real { name, .. }
            | Variable::Integer { name, .. }
            | Variable::Categorical { name, .. }
            | Variable::Catalogue { name, .. } => name,
        }
    }

    /// Whether it is a continuous gene of the optimiser (real or integer).
    #[must_use]
    pub fn is_continuous(&self) -> bool {
        matches!(self, Variable::Real { .. } | Variable::Integer { .. })
    }

    /// The vehicle keys it sets.
    fn keys(&self) -> Vec<&str> {
        match self {
            Variable::Real { key, .. }
            | Variable::Integer { key, .. }
            | Variable::Categorical { key, .. } => vec![key],
            Variable::Catalogue { sets, .. } => {
                let mut k: Vec<&str> = sets.iter().flatten().map(|(k, _)| k.as_str()).collect();
                k.sort_unstable();
                k.dedup();
                k
            }
        }
    }
}

/// A variable's value in a design, as results show it.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignValue {
    /// Real or integer.
    Number(f64),
    /// A categorical value or catalogue level, as text.
    Label(String),
}

impl std::fmt::Display for DesignValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignValue::Number(x) => write!(f, "{x}"),
            DesignValue::Label(s) => write!(f, "{s}"),
        }
    }
}

/// A variable's value as decoded from a point: a number, or the index of a level.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Decoded {
    /// Real or integer value.
    Number(f64),
    /// Level of a categorical or catalogue variable.
    Level(usize),
}

/// The variables of a study and the vehicles they act on (see the module doc).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSpace {
    /// The variables, in file order.
    pub variables: Vec<Variable>,
    /// For each variable, the vehicle it is scoped to (`None`: every vehicle holding its
    /// keys).
    pub scopes: Vec<Option<usize>>,
    /// For each vehicle, the checked key path of every key a variable sets on it.
    keys: Vec<BTreeMap<String, KeyPath>>,
}

impl DesignSpace {
    /// Checks every key each variable sets against the specs of the vehicles it applies to.
    ///
    /// # Errors
    /// The index of the first variable a vehicle cannot take, the field of the study file to
    /// point at (`key` or `values`), and why: a real or integer variable on a key that does not
    /// hold a number (a text key such as `hull.added_mass_coriolis`), or a categorical value
    /// of the wrong kind. Found here, before any evaluation runs.
    pub fn new(
        variables: Vec<Variable>,
        scopes: Vec<Option<usize>>,
        specs: &[&VehicleSpec],
    ) -> Result<Self, (usize, &'static str, String)> {
        let mut keys = vec![BTreeMap::new(); specs.len()];
        for (i, v) in variables.iter().enumerate() {
            for (m, spec) in specs.iter().enumerate() {
                if scopes[i].is_some_and(|s| s != m) {
                    continue;
                }
                for k in v.keys() {
                    let Ok(kp) = spec.key_path(k) else { continue };
                    match v {
                        Variable::Categorical { values, .. } => {
                            for x in values {
                                Assignment::new(&kp, x.clone()).map_err(|e| (i, "values", e))?;
                            }
                        }
                        Variable::Real { .. } | Variable::Integer { .. } => {
                            if !matches!(kp.kind(), ValueKind::Float | ValueKind::Integer) {
                                return Err((
                                    i,
                                    "key",
                                    format!(
                                        "`{k}` holds {}, not a number: a real or integer variable cannot set it (list its values in a categorical variable)",
                                        kp.kind().name()
                                    ),
                                ));
                            }
                        }
                        Variable::Catalogue { .. } => {}
                    }
                    keys[m].insert(k.to_string(), kp);
                }
            }
        }
        Ok(Self {
            variables,
            scopes,
            keys,
        })
    }

    /// The space the optimiser sees: continuous genes (real, integer) then categorical ones,
    /// each in file order.
    #[must_use]
    pub fn space(&self) -> Space {
        let mut s = Space::default();
        for v in &self.variables {
            match v {
                Variable::Real { .. } => s.continuous.push(Continuous::Real),
                Variable::Integer { lower, upper, .. } => {
                    s.continuous
                        .push(Continuous::Integer((upper - lower + 1) as usize));
                }
                Variable::Categorical { values, .. } => s.categorical.push(values.len()),
                Variable::Catalogue { labels, .. } => s.categorical.push(labels.len()),
            }
        }
        s
    }

    /// Each variable's value at a point (coordinates outside [0, 1] are clamped).
    #[must_use]
    pub fn decode(&self, p: &Point) -> Vec<Decoded> {
        let (mut ci, mut ki) = (0, 0);
        self.variables
            .iter()
            .map(|v| match v {
                Variable::Real {
                    lower, upper, log, ..
                } => {
                    let u = p.unit[ci].clamp(0.0, 1.0);
                    ci += 1;
                    Decoded::Number(if *log {
                        lower * (upper / lower).powf(u)
                    } else {
                        lower + u * (upper - lower)
                    })
                }
                Variable::Integer { lower, upper, .. } => {
                    let u = p.unit[ci].clamp(0.0, 1.0);
                    ci += 1;
                    let n = upper - lower + 1;
                    Decoded::Number((lower + ((u * n as f64).floor() as i64).min(n - 1)) as f64)
                }
                Variable::Categorical { .. } | Variable::Catalogue { .. } => {
                    ki += 1;
                    Decoded::Level(p.level[ki - 1])
                }
            })
            .collect()
    }

    /// The point of given values: the inverse of [`DesignSpace::decode`] (a value outside a
    /// variable's bounds is clamped to them).
    #[must_use]
    pub fn encode(&self, values: &[Decoded]) -> Point {
        let mut p = Point::default();
        for (v, d) in self.variables.iter().zip(values) {
            match (v, *d) {
                (
                    Variable::Real {
                        lower, upper, log, ..
                    },
                    Decoded::Number(x),
                ) => p.unit.push(
                    if *log {
                        (x / lower).ln() / (upper / lower).ln()
                    } else {
                        (x - lower) / (upper - lower)
                    }
                    .clamp(0.0, 1.0),
                ),
                (Variable::Integer { lower, upper, .. }, Decoded::Number(x)) => {
                    let n = (upper - lower + 1) as f64;
                    p.unit.push(((x - *lower as f64 + 0.5) / n).clamp(0.0, 1.0));
                }
                // A level for a continuous variable stands for "no value": the middle of its
                // range.
                (Variable::Real { .. } | Variable::Integer { .. }, Decoded::Level(_)) => {
                    p.unit.push(0.5);
                }
                (_, Decoded::Level(l)) => p.level.push(l),
                // A number for a categorical variable: its first level.
                (_, Decoded::Number(_)) => p.level.push(0),
            }
        }
        p
    }

    /// Each variable's value at a point, as results show it.
    #[must_use]
    pub fn values(&self, p: &Point) -> Vec<DesignValue> {
        self.variables
            .iter()
            .zip(self.decode(p))
            .map(|(v, d)| match (v, d) {
                (Variable::Categorical { values, .. }, Decoded::Level(l)) => {
                    DesignValue::Label(match &values[l] {
                        toml::Value::String(s) => s.clone(),
                        other => other.to_string(),
                    })
                }
                (Variable::Catalogue { labels, .. }, Decoded::Level(l)) => {
                    DesignValue::Label(labels[l].clone())
                }
                (_, Decoded::Number(x)) => DesignValue::Number(x),
                (_, Decoded::Level(l)) => DesignValue::Number(l as f64),
            })
            .collect()
    }

    /// The cache and journal key of a point: the bit pattern of each variable's decoded value
    /// (a level as its index). Points that decode to the same design share it.
    #[must_use]
    pub fn key(&self, p: &Point) -> DesignKey {
        DesignKey(
            self.decode(p)
                .into_iter()
                .map(|d| match d {
                    Decoded::Number(x) => x.to_bits(),
                    Decoded::Level(l) => l as u64,
                })
                .collect(),
        )
    }

    /// The assignments a point makes on vehicle `m`: every variable in scope whose keys the
    /// vehicle holds, in variable order.
    ///
    /// # Errors
    /// A value its key cannot take (a fractional value for a whole-number key).
    pub fn assignments(&self, m: usize, p: &Point) -> Result<Vec<Assignment>, String> {
        let keys = &self.keys[m];
        let mut out = Vec::new();
        for ((v, d), scope) in self.variables.iter().zip(self.decode(p)).zip(&self.scopes) {
            if scope.is_some_and(|s| s != m) {
                continue;
            }
            match (v, d) {
                (
                    Variable::Real { key, .. } | Variable::Integer { key, .. },
                    Decoded::Number(x),
                ) => {
                    if let Some(kp) = keys.get(key) {
                        out.push(Assignment::number(kp, x)?);
                    }
                }
                (Variable::Categorical { key, values, .. }, Decoded::Level(l)) => {
                    if let Some(kp) = keys.get(key) {
                        out.push(Assignment::new(kp, values[l].clone())?);
                    }
                }
                (Variable::Catalogue { sets, .. }, Decoded::Level(l)) => {
                    for (k, x) in &sets[l] {
                        if let Some(kp) = keys.get(k) {
                            out.push(Assignment::number(kp, *x)?);
                        }
                    }
                }
                _ => return Err(format!("variable `{}` decoded to no value", v.name())),
            }
        }
        Ok(out)
    }

    /// The starting point: each variable at the first in-scope vehicle's value (or its
    /// `initial`), a catalogue at the level nearest the vehicle as given; the middle of the
    /// range (or the first level) where there is none.
    #[must_use]
    pub fn initial(&self, initial: &[Option<f64>], specs: &[&VehicleSpec]) -> Point {
        let mut values = Vec::with_capacity(self.variables.len());
        for (i, v) in self.variables.iter().enumerate() {
            let value_of = |key: &str| {
                specs
                    .iter()
                    .enumerate()
                    .filter(|(k, _)| self.scopes[i].is_none_or(|s| s == *k))
                    .find_map(|(_, s)| s.value(key).cloned())
            };
            let number =
                |c: &toml::Value| c.as_float().or_else(|| c.as_integer().map(|i| i as f64));
            let given = |key: &str| {
                initial
                    .get(i)
                    .copied()
                    .flatten()
                    .or_else(|| value_of(key).as_ref().and_then(number))
            };
            values.push(match v {
                Variable::Real {
                    key, lower, upper, ..
                } => given(key)
                    .filter(|x| (*lower..=*upper).contains(x))
                    .map_or(Decoded::Level(usize::MAX), Decoded::Number),
                Variable::Integer {
                    key, lower, upper, ..
                } => given(key)
                    .filter(|x| (*lower as f64..=*upper as f64).contains(x))
                    .map_or(Decoded::Level(usize::MAX), Decoded::Number),
                Variable::Categorical { key, values, .. } => Decoded::Level(
                    value_of(key)
                        .and_then(|c| values.iter().position(|v| *v == c))
                        .unwrap_or(0),
                ),
                Variable::Catalogue { sets, .. } => {
                    // The level nearest the baseline vehicle (largest relative difference over
                    // the keys it sets), so that "baseline" means the vehicle as shipped.
                    let gap = |s: &Vec<(String, f64)>| {
                        s.iter()
                            .map(|(k, x)| {
                                value_of(k)
                                    .as_ref()
                                    .and_then(number)
                                    .map_or(f64::INFINITY, |c| {
                                        ((x - c) / c.abs().max(1e-300)).abs()
                                    })
                            })
                            .fold(0.0, f64::max)
                    };
                    Decoded::Level(
                        (0..sets.len())
                            .min_by(|&a, &b| gap(&sets[a]).total_cmp(&gap(&sets[b])))
                            .unwrap_or(0),
                    )
                }
            });
        }
        self.encode(&values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn space() -> DesignSpace {
        let variables = vec![
            Variable::Real {
                name: "arm".into(),
                key: "tendon.arm_radius_m".into(),
                lower: 0.01,
                upper: 0.03,
                log: false,
            },
            Variable::Real {
                name: "gain".into(),
                key: "servo.kp".into(),
                lower: 0.5,
                upper: 400.0,
                log: true,
            },
            Variable::Integer {
                name: "joints".into(),
                key: "tail.joints".into(),
                lower: 4,
                upper: 12,
            },
            Variable::Categorical {
                name: "mode".into(),
                key: "drive.mode".into(),
                values: vec!["a".into(), "b".into(), "c".into()],
            },
        ];
        DesignSpace::new(variables, vec![None; 4], &[]).unwrap()
    }

    #[test]
    fn decoding_an_encoded_design_gives_it_back() {
        let s = space();
        for (arm, gain, joints, mode) in [
            (0.01, 0.5, 4.0, 0),
            (0.017, 3.3, 7.0, 2),
            (0.03, 400.0, 12.0, 1),
        ] {
            let d = [
                Decoded::Number(arm),
                Decoded::Number(gain),
                Decoded::Number(joints),
                Decoded::Level(mode),
            ];
            let back = s.decode(&s.encode(&d));
            let number = |x: Decoded| match x {
                Decoded::Number(v) => v,
                Decoded::Level(_) => f64::NAN,
            };
            // Reals to rounding (1e-12 relative), integers and levels exactly.
            assert_relative_eq!(number(back[0]), arm, max_relative = 1e-12);
            assert_relative_eq!(number(back[1]), gain, max_relative = 1e-12);
            assert_eq!(back[2], d[2]);
            assert_eq!(back[3], d[3]);
        }
    }

    #[test]
    fn encoding_a_decoded_point_lands_in_the_same_design() {
        let s = space();
        let sp = s.space();
        assert_eq!((sp.continuous.len(), sp.categorical), (3, vec![3]));
        for k in 0..50 {
            let u = f64::from(k) / 49.0;
            let p = Point {
                unit: vec![u, 1.0 - u, (u * 7.3).fract()],
                level: vec![k as usize % 3],
            };
            let q = s.encode(&s.decode(&p));
            // The same design: reals to rounding, the integer and the level exactly (an
            // integer gene moves to the middle of its cell).
            let (dp, dq) = (s.decode(&p), s.decode(&q));
            assert_eq!(dq[2..], dp[2..], "point {p:?}");
            assert_relative_eq!(q.unit[0], p.unit[0], epsilon = 1e-12);
            assert_relative_eq!(q.unit[1], p.unit[1], epsilon = 1e-12);
        }
        // Two points in one integer cell are one design.
        let a = Point {
            unit: vec![0.5, 0.5, 0.34],
            level: vec![0],
        };
        let b = Point {
            unit: vec![0.5, 0.5, 0.36],
            level: vec![0],
        };
        assert_eq!(s.key(&a), s.key(&b));
        let v = s.values(&a);
        let num = |d: &DesignValue| match d {
            DesignValue::Number(x) => *x,
            DesignValue::Label(_) => f64::NAN,
        };
        assert_relative_eq!(num(&v[0]), 0.02, max_relative = 1e-12);
        assert_relative_eq!(num(&v[1]), (0.5f64 * 400.0).sqrt(), max_relative = 1e-12);
        assert_eq!(
            v[2..],
            [DesignValue::Number(7.0), DesignValue::Label("a".into())]
        );
    }
}
