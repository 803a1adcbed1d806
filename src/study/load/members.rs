//! The vehicles of a study: the one `vehicle`, or the labelled `[[vehicles]]`, each loaded
//! from a shipped name or a file beside the study, with the study's `set` and then its own
//! applied.

use super::Ctx;
use crate::config::VehicleSpec;
use crate::error::LoadError;
use crate::study::spec::{Member, MemberSpec, SpecError, StudyFile};

impl Ctx<'_> {
    /// Loads the vehicles of the study, in file order (one for a single-vehicle study).
    ///
    /// # Errors
    /// Neither or both of `vehicle` and `[[vehicles]]`, a bad or repeated label, a vehicle
    /// that does not load, or a `set` it rejects (named at its line of the study file).
    pub(in crate::study) fn members(&self, file: &StudyFile) -> Result<Vec<Member>, SpecError> {
        let specs: Vec<MemberSpec> = match (file.vehicle.is_empty(), file.vehicles.is_empty()) {
            (false, true) => vec![MemberSpec {
                label: String::new(),
                file: file.vehicle.clone(),
                set: Vec::new(),
            }],
            (true, false) => file.vehicles.clone(),
            (false, false) => {
                return Err(self.key_err(
                    None,
                    "vehicles",
                    "vehicles".into(),
                    "give `vehicle` or [[vehicles]], not both".into(),
                ))
            }
            (true, true) => {
                return Err(self.key_err(
                    None,
                    "vehicle",
                    "vehicle".into(),
                    "missing: `vehicle = \"tendon\"` (or a file), or [[vehicles]] entries".into(),
                ))
            }
        };
        let mut members: Vec<Member> = Vec::new();
        for (i, m) in specs.iter().enumerate() {
            if file.vehicles.is_empty() {
                // The single vehicle of a one-vehicle study needs no label.
            } else if m.label.is_empty()
                || !m
                    .label
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
                || members.iter().any(|x| x.label == m.label)
            {
                return Err(self.key_err(
                    Some(("vehicles", i)),
                    "label",
                    format!("vehicles[{i}].label"),
                    format!(
                        "`{}`: a unique label of letters, digits, `_` and `-` (it prefixes the vehicle's metrics)",
                        m.label
                    ),
                ));
            }
            members.push(self.member(file, i, m)?);
        }
        Ok(members)
    }

    /// Loads vehicle `i` of the study and applies the study's `set`, then its own: each parsed
    /// against the vehicle's spec, so an unknown key fails here, at its line of the study file.
    fn member(&self, file: &StudyFile, i: usize, m: &MemberSpec) -> Result<Member, SpecError> {
        let spec = VehicleSpec::load(&crate::config::vehicle_named_in(&self.dir(), &m.file))?;
        let mut design = Vec::new();
        for (j, s) in file.set.iter().chain(&m.set).enumerate() {
            let own = j >= file.set.len();
            design.push(spec.parse_set(s).map_err(|e| {
                let (section, at) = if own {
                    (Some(("vehicles", i)), format!("vehicles[{i}].set"))
                } else {
                    (None, "set".to_string())
                };
                let message = match &e {
                    LoadError::Override { message, .. } => {
                        format!("`{}`: {message}", crate::error::shown(s))
                    }
                    other => other.to_string(),
                };
                self.key_err(section, "set", at, message)
            })?);
        }
        Ok(Member {
            label: m.label.clone(),
            cfg: spec.build(&design)?,
        })
    }
}
