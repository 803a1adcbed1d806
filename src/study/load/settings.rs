//! The study-wide settings: the name, the budget and the limits of one evaluation, the failure
//! policy, the method and the study kind it implies, and the method's settings checked against
//! the design space once everything else has loaded.

use super::Ctx;
use crate::eval::FailurePolicy;
use crate::optim::OptimError;
use crate::study::method::Method;
use crate::study::spec::{SpecError, Study, StudyFile, StudyKind};

impl Ctx<'_> {
    /// Checks the name, the budget, the time limit, the constraint penalty and the failure
    /// policy.
    ///
    /// # Errors
    /// [`SpecError::Key`] naming the first bad one.
    pub(in crate::study) fn check_limits(&self, file: &StudyFile) -> Result<(), SpecError> {
        if file.name.trim().is_empty()
            || !file
                .name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            return Err(self.key_err(
                None,
                "name",
                "name".into(),
                format!(
                    "`{}`: use letters, digits, `_` and `-` (it names the output folder)",
                    file.name
                ),
            ));
        }
        if file.budget == 0 {
            return Err(self.key_err(None, "budget", "budget".into(), "must be ≥ 1".into()));
        }
        if let Some(t) = file.time_limit_s {
            if !(t > 0.0 && t <= crate::error::limits::MAX_DURATION_S) {
                return Err(self.key_err(
                    None,
                    "time_limit_s",
                    "time_limit_s".into(),
                    format!(
                        "{t}: must lie in (0, {}] s",
                        crate::error::limits::MAX_DURATION_S
                    ),
                ));
            }
        }
        if !(file.constraint_penalty.is_finite() && file.constraint_penalty >= 0.0) {
            return Err(self.key_err(
                None,
                "constraint_penalty",
                "constraint_penalty".into(),
                format!("{}: must be finite and ≥ 0", file.constraint_penalty),
            ));
        }
        match (
            file.on_failure.policies().any(FailurePolicy::Penalty),
            file.failure_penalty,
        ) {
            (true, None) => Err(self.key_err(
                None,
                "on_failure",
                "failure_penalty".into(),
                "a \"penalty\" policy in on_failure needs failure_penalty = <cost>".into(),
            )),
            (_, Some(p)) if !p.is_finite() => Err(self.key_err(
                None,
                "failure_penalty",
                "failure_penalty".into(),
                format!("{p}: must be finite"),
            )),
            _ => Ok(()),
        }
    }

    /// Reads the method from `[optimiser]` and settles the study kind: the one the method
    /// implies, which a `kind` in the file must match. The kind is written into `file`.
    ///
    /// # Errors
    /// An unknown method or setting, or a `kind` the method is not.
    pub(in crate::study) fn method(
        &self,
        file: &mut StudyFile,
    ) -> Result<(Method, StudyKind), SpecError> {
        let method = Method::from_table(&file.optimiser).map_err(|e| {
            let (key, message) = match e {
                OptimError::BadSetting { key, reason } => (key, reason),
                other => ("method".to_string(), other.to_string()),
            };
            self.setting_err(&key, message)
        })?;
        let implied = method.kind();
        let kind = file.kind.unwrap_or(implied);
        if kind != implied {
            return Err(self.key_err(
                None,
                "kind",
                "kind".into(),
                format!(
                    "method `{}` is a {implied:?} method, not {kind:?}",
                    method.name()
                ),
            ));
        }
        file.kind = Some(kind);
        Ok((method, kind))
    }

    /// Builds the study's optimiser once, so that settings that are bad for this design space
    /// or budget fail here, before anything is written.
    ///
    /// # Errors
    /// [`SpecError::Key`] naming the setting (or `budget`).
    pub(in crate::study) fn check_optimiser(&self, study: &Study) -> Result<(), SpecError> {
        crate::study::build_optimiser(study).map_err(|e| {
            let (key, message) = match &e {
                OptimError::Setting { key, value, reason } if value.is_empty() => {
                    ((*key).to_string(), reason.clone())
                }
                OptimError::Setting { key, value, reason } => {
                    ((*key).to_string(), format!("{value}: {reason}"))
                }
                OptimError::BadSetting { key, reason } => (key.clone(), reason.clone()),
                _ => ("method".to_string(), e.to_string()),
            };
            if key == "budget" {
                self.key_err(None, &key, key.clone(), message)
            } else {
                self.setting_err(&key, message)
            }
        })?;
        Ok(())
    }

    /// The error of setting `key` of `[optimiser]`, shown as `optimiser.<key>`.
    fn setting_err(&self, key: &str, message: String) -> SpecError {
        self.key_err(
            Some(("optimiser", 0)),
            key,
            format!("optimiser.{key}"),
            message,
        )
    }
}
