//! The design variables: each `[[variables]]` entry's vehicle scope and key, its bounds
//! against the key's stated range, and its compilation into a real, integer or categorical
//! [`Variable`] (catalogue variables in [`super::catalogue`]); then the design space.

use std::path::PathBuf;

use super::Ctx;
use crate::config::VehicleSpec;
use crate::study::spec::{
    DesignSpace, Goal, Member, Scale, SpecError, StudyFile, VarType, Variable, VariableSpec,
};

/// The variables of a study, compiled, before they make its design space.
#[derive(Debug)]
pub(in crate::study) struct Compiled {
    /// The variables, in file order.
    pub(in crate::study) variables: Vec<Variable>,
    /// For each variable, the index of the one vehicle it applies to, or `None` for all.
    pub(in crate::study) scopes: Vec<Option<usize>>,
    /// The catalogue files the variables read, in file order.
    pub(in crate::study) catalogues: Vec<PathBuf>,
}

/// One `[[variables]]` entry being compiled: its errors name its section and its keys.
#[derive(Clone, Copy)]
pub(super) struct Entry<'c, 'a> {
    /// The study file.
    pub(super) cx: &'c Ctx<'a>,
    /// The entry's index among the `[[variables]]`.
    pub(super) i: usize,
}

/// The range a real variable must respect: the stated range of its key in every vehicle it
/// applies to (their intersection), and where the first of them is stated.
struct StatedRange {
    /// Lower end.
    lower: f64,
    /// Upper end.
    upper: f64,
    /// `file:line` of the first vehicle file that states it.
    at: String,
}

/// Whether a variable of `scope` applies to vehicle `k` of the study.
pub(super) fn applies(scope: Option<usize>, k: usize) -> bool {
    scope.is_none_or(|s| s == k)
}

impl Ctx<'_> {
    /// Compiles every `[[variables]]` entry, filling in its defaults (name, bounds) in `file`;
    /// a real variable whose bounds leave its key's stated range adds to `warnings` (or, in a
    /// calibration, fails).
    ///
    /// # Errors
    /// [`SpecError::Key`] naming the first bad entry, no variables at all, or a name used
    /// twice; a catalogue that does not load.
    pub(in crate::study) fn variables(
        &self,
        file: &mut StudyFile,
        members: &[Member],
        warnings: &mut Vec<String>,
    ) -> Result<Compiled, SpecError> {
        // A calibration fits targets: its variables may search only inside their ranges.
        let calibration =
            !file.objectives.is_empty() && file.objectives.iter().all(|o| o.goal == Goal::Target);
        let mut compiled = Compiled {
            variables: Vec::new(),
            scopes: Vec::new(),
            catalogues: Vec::new(),
        };
        for (i, v) in file.variables.iter_mut().enumerate() {
            let entry = Entry { cx: self, i };
            let scope = entry.scope(v, members)?;
            compiled.scopes.push(scope);
            let range = if v.kind != VarType::Catalogue {
                entry.key_range(v, scope, members)?
            } else if v.name.is_empty() {
                return Err(entry.err("type", "name", "a catalogue variable needs a name".into()));
            } else {
                None
            };
            if v.kind == VarType::Real {
                entry.fit_range(v, range.as_ref(), calibration, warnings)?;
            }
            let var = match v.kind {
                VarType::Real => entry.real(v)?,
                VarType::Integer => entry.integer(v)?,
                VarType::Categorical => entry.categorical(v)?,
                VarType::Catalogue => {
                    let (var, cpath) = entry.catalogue(v, scope, members)?;
                    compiled.catalogues.push(cpath);
                    var
                }
            };
            compiled.variables.push(var);
        }
        let variables = &compiled.variables;
        if variables.is_empty() {
            return Err(self.key_err(
                None,
                "variables",
                "variables".into(),
                "a study needs at least one [[variables]] entry".into(),
            ));
        }
        for (i, a) in variables.iter().enumerate() {
            if variables[..i].iter().any(|b| b.name() == a.name()) {
                return Err(self.key_err(
                    Some(("variables", i)),
                    "key",
                    format!("variables[{i}]"),
                    format!("`{}` appears twice", a.name()),
                ));
            }
        }
        Ok(compiled)
    }

    /// The design space of the compiled variables on the study's vehicles.
    ///
    /// # Errors
    /// A variable whose values a vehicle rejects, named at its `values`.
    pub(in crate::study) fn design_space(
        &self,
        variables: Vec<Variable>,
        scopes: Vec<Option<usize>>,
        members: &[Member],
    ) -> Result<DesignSpace, SpecError> {
        let specs: Vec<&VehicleSpec> = members.iter().map(|m| &m.cfg.spec).collect();
        DesignSpace::new(variables, scopes, &specs).map_err(|(i, field, message)| {
            self.key_err(
                Some(("variables", i)),
                field,
                format!("variables[{i}].{field}"),
                message,
            )
        })
    }
}

impl Entry<'_, '_> {
    /// The error of `key` in this entry, shown as `variables[i].<field>`.
    pub(super) fn err(&self, key: &str, field: &str, message: String) -> SpecError {
        let i = self.i;
        self.cx.key_err(
            Some(("variables", i)),
            key,
            format!("variables[{i}].{field}"),
            message,
        )
    }

    /// The vehicle the entry is limited to by its `vehicle` label, or `None` for all.
    fn scope(&self, v: &VariableSpec, members: &[Member]) -> Result<Option<usize>, SpecError> {
        let Some(l) = &v.vehicle else {
            return Ok(None);
        };
        let k = members.iter().position(|m| &m.label == l).ok_or_else(|| {
            self.err(
                "vehicle",
                "vehicle",
                format!(
                    "`{l}` is not the label of a vehicle of this study ({})",
                    members
                        .iter()
                        .map(|m| format!("`{}`", m.label))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )
        })?;
        Ok(Some(k))
    }

    /// Checks that the entry's key is a value of a vehicle it applies to, names the entry
    /// after its key if it has no name, and returns the key's stated range.
    fn key_range(
        &self,
        v: &mut VariableSpec,
        scope: Option<usize>,
        members: &[Member],
    ) -> Result<Option<StatedRange>, SpecError> {
        if v.key.is_empty() {
            return Err(self.err("key", "key", "missing vehicle key path".into()));
        }
        let holders: Vec<usize> = (0..members.len())
            .filter(|&k| applies(scope, k) && members[k].cfg.spec.value(&v.key).is_some())
            .collect();
        let Some(&first) = holders.first() else {
            return Err(self.err(
                "key",
                "key",
                format!(
                    "`{}` is not a key of the vehicle file {}",
                    v.key,
                    scope
                        .map_or(&members[0].cfg.path, |k| &members[k].cfg.path)
                        .display()
                ),
            ));
        };
        let current = members[first].cfg.spec.value(&v.key);
        if current.is_some_and(toml::Value::is_table) {
            return Err(self.err("key", "key", format!("`{}` is a table, not a value", v.key)));
        }
        let mut range: Option<StatedRange> = None;
        for &k in &holders {
            if let Some(a) = members[k].cfg.annotation(&v.key) {
                if let Some((lo, hi)) = a.range {
                    range = Some(match range {
                        None => StatedRange {
                            lower: lo,
                            upper: hi,
                            at: format!("{}:{}", a.file.display(), a.line),
                        },
                        Some(r) => StatedRange {
                            lower: r.lower.max(lo),
                            upper: r.upper.min(hi),
                            at: r.at,
                        },
                    });
                }
            }
        }
        if v.name.is_empty() {
            v.name.clone_from(&v.key);
        }
        Ok(range)
    }

    /// Fills in a real entry's missing bounds from the stated range, and checks that its
    /// bounds stay inside it: a warning if not, an error in a calibration.
    fn fit_range(
        &self,
        v: &mut VariableSpec,
        range: Option<&StatedRange>,
        calibration: bool,
        warnings: &mut Vec<String>,
    ) -> Result<(), SpecError> {
        let Some(r) = range else {
            return Ok(());
        };
        v.lower = v.lower.or(Some(r.lower));
        v.upper = v.upper.or(Some(r.upper));
        let (Some(lo), Some(hi)) = (v.lower, v.upper) else {
            return Ok(());
        };
        if lo < r.lower || hi > r.upper {
            let what = format!(
                "bounds [{lo}, {hi}] leave the stated range [{}, {}] of `{}` ({})",
                r.lower, r.upper, v.key, r.at
            );
            if calibration {
                return Err(self.err(
                    "lower",
                    "lower",
                    format!("{what}: a calibration searches only inside the ranges; narrow the bounds (or omit them to use the range)"),
                ));
            }
            warnings.push(format!(
                "{}: variables[{}]: {what}; designs outside it go beyond what the vehicle file vouches for",
                self.cx.path.display(),
                self.i
            ));
        }
        Ok(())
    }

    /// The entry's bounds: both given, finite and ordered.
    fn bounds(&self, v: &VariableSpec) -> Result<(f64, f64), SpecError> {
        let (Some(lo), Some(hi)) = (v.lower, v.upper) else {
            return Err(self.err("key", "lower", "lower and upper are required".into()));
        };
        if !(lo.is_finite() && hi.is_finite()) {
            return Err(self.err("lower", "lower", "bounds must be finite".into()));
        }
        if lo >= hi {
            return Err(self.err(
                "lower",
                "lower",
                format!("lower {lo} must be below upper {hi}"),
            ));
        }
        Ok((lo, hi))
    }

    /// A real variable: a log scale needs a positive lower bound, and `initial` lies within
    /// the bounds.
    fn real(&self, v: &VariableSpec) -> Result<Variable, SpecError> {
        let (lo, hi) = self.bounds(v)?;
        if v.scale == Scale::Log && lo <= 0.0 {
            return Err(self.err(
                "lower",
                "lower",
                format!("{lo}: a log scale needs lower > 0"),
            ));
        }
        if let Some(x) = v.initial {
            if !(lo..=hi).contains(&x) {
                return Err(self.err("initial", "initial", format!("{x} is outside [{lo}, {hi}]")));
            }
        }
        Ok(Variable::Real {
            name: v.name.clone(),
            key: v.key.clone(),
            lower: lo,
            upper: hi,
            log: v.scale == Scale::Log,
        })
    }

    /// An integer variable: whole bounds within ±10¹².
    fn integer(&self, v: &VariableSpec) -> Result<Variable, SpecError> {
        let (lo, hi) = self.bounds(v)?;
        if lo.abs() > 1e12 || hi.abs() > 1e12 {
            return Err(self.err(
                "lower",
                "lower",
                "integer bounds must lie within ±10¹²".into(),
            ));
        }
        if lo.fract() != 0.0 || hi.fract() != 0.0 {
            return Err(self.err(
                "lower",
                "lower",
                "integer bounds must be whole numbers".into(),
            ));
        }
        Ok(Variable::Integer {
            name: v.name.clone(),
            key: v.key.clone(),
            lower: lo as i64,
            upper: hi as i64,
        })
    }

    /// A categorical variable: at least two values.
    fn categorical(&self, v: &VariableSpec) -> Result<Variable, SpecError> {
        if v.values.len() < 2 {
            return Err(self.err("values", "values", "needs at least two values".into()));
        }
        Ok(Variable::Categorical {
            name: v.name.clone(),
            key: v.key.clone(),
            values: v.values.clone(),
        })
    }
}
