//! The vehicle model as an evaluator [`Problem`]: a point of the design space decoded into
//! each vehicle's typed design, built from its spec and run through the study's manoeuvres
//! under the evaluation's deadline, failures reported by class.

use super::spec::Study;
use crate::eval::{DesignKey, EvalFailure, Problem};
use crate::optim::Point;
use crate::sim::{Deadline, SimSettings};

/// The vehicle model as an evaluator [`Problem`].
pub struct VehicleProblem<'s> {
    study: &'s Study,
}

impl<'s> VehicleProblem<'s> {
    /// Wraps a study.
    #[must_use]
    pub fn new(study: &'s Study) -> Self {
        Self { study }
    }
}

impl Problem for VehicleProblem<'_> {
    fn metric_names(&self) -> &[String] {
        &self.study.metric_names
    }

    fn key(&self, p: &Point) -> DesignKey {
        self.study.design_space.key(p)
    }

    fn evaluate(&self, p: &Point, deadline: Option<Deadline>) -> Result<Vec<f64>, EvalFailure> {
        let mut out = Vec::with_capacity(self.study.metric_names.len());
        for (k, member) in self.study.members.iter().enumerate() {
            let cfg = self
                .study
                .member_vehicle(k, p)
                .map_err(|e| EvalFailure::InvalidDesign {
                    vehicle: member.label.clone(),
                    message: e.to_string(),
                })?;
            let sim = SimSettings {
                deadline,
                ..cfg.sim
            };
            for &m in &self.study.maneuvers {
                let (metrics, _) = cfg
                    .run_with(m, &sim)
                    .map_err(|e| EvalFailure::of_sim(&member.label, m.name(), &e))?;
                out.extend(metrics.list().into_iter().map(|(_, v)| v));
            }
        }
        Ok(out)
    }
}
