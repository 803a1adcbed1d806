//! What a finished study warns about (`summary.json`'s `warnings`, the report, the console):
//! results that are computed but should not be taken at face value.
//!
//! - a variable of the best design within [`BOUND_MARGIN`] (1 %) of its range's end (in the
//!   variable's scale): the optimum may lie outside the range searched;
//! - a best design that violates its constraints: no evaluated design was feasible;
//! - more than [`MAX_FAILURE_FRACTION`] (5 %) of the evaluations failed, with the count of
//!   each failure class and the first reason;
//! - the manoeuvre validity warnings ([`crate::maneuver::validity`]) of the best design, and
//!   how many evaluations raised any.

use std::collections::BTreeMap;

use super::{DesignValue, Study, StudyKind, StudyResult, Variable};
use crate::eval::Status;

/// A variable closer than this fraction of its range to a bound is "at the bound".
pub const BOUND_MARGIN: f64 = 0.01;
/// Above this fraction of failed evaluations the study warns.
pub const MAX_FAILURE_FRACTION: f64 = 0.05;

/// Where `x` lies in `[lower, upper]` as a fraction of the range (on a log scale for a log
/// variable).
fn fraction(x: f64, lower: f64, upper: f64, log: bool) -> f64 {
    if log {
        (x.ln() - lower.ln()) / (upper.ln() - lower.ln())
    } else {
        (x - lower) / (upper - lower)
    }
}

/// The variables of `values` within [`BOUND_MARGIN`] of a bound, as warnings.
fn at_bounds(study: &Study, values: &[DesignValue]) -> Vec<String> {
    let mut out = Vec::new();
    for (v, d) in study.design_space.variables.iter().zip(values) {
        let DesignValue::Number(x) = d else { continue };
        let (lower, upper, log) = match v {
            Variable::Real {
                lower, upper, log, ..
            } => (*lower, *upper, *log),
            Variable::Integer { lower, upper, .. } if upper > lower => {
                (*lower as f64, *upper as f64, false)
            }
            _ => continue,
        };
        let f = fraction(*x, lower, upper, log);
        let (side, bound) = if f <= BOUND_MARGIN {
            ("lower", lower)
        } else if f >= 1.0 - BOUND_MARGIN {
            ("upper", upper)
        } else {
            continue;
        };
        out.push(format!(
            "best design: {} = {} is at its {side} bound {} (within {:.0} % of the range); the optimum may lie outside it",
            v.name(),
            crate::config::format_f64(*x),
            crate::config::format_f64(bound),
            100.0 * BOUND_MARGIN
        ));
    }
    out
}

/// The warnings of a finished study run.
#[must_use]
pub fn warnings(study: &Study, res: &StudyResult) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(b) = res.best {
        let rec = &res.records[b];
        if study.kind == StudyKind::Optimise {
            out.extend(at_bounds(study, &study.design(&rec.point)));
            if rec.outcome.violation > 0.0 {
                out.push(format!(
                    "best design violates its constraints (total violation {:.4}): no evaluated design was feasible; relax the constraints or widen the ranges",
                    rec.outcome.violation
                ));
            }
        }
        for w in crate::maneuver::validity::warnings_by_name(&study.metric_names, &rec.metrics) {
            out.push(format!("best design: {w}"));
        }
    }
    let n = res.records.len();
    let failed: Vec<_> = res
        .records
        .iter()
        .filter_map(|r| match &r.status {
            Status::Failed(f) => Some(f),
            Status::Ok => None,
        })
        .collect();
    if n > 0 && failed.len() as f64 > MAX_FAILURE_FRACTION * n as f64 {
        let mut classes: BTreeMap<String, usize> = BTreeMap::new();
        for f in &failed {
            *classes.entry(f.class().name().to_string()).or_default() += 1;
        }
        let by_class: Vec<String> = classes.iter().map(|(c, k)| format!("{k} {c}")).collect();
        out.push(format!(
            "{} of {n} evaluations ({:.0} %, above {:.0} %) failed: {}; the first: {}",
            failed.len(),
            100.0 * failed.len() as f64 / n as f64,
            100.0 * MAX_FAILURE_FRACTION,
            by_class.join(", "),
            failed[0]
        ));
    }
    let flagged = res
        .records
        .iter()
        .filter(|r| {
            matches!(r.status, Status::Ok)
                && !crate::maneuver::validity::warnings_by_name(&study.metric_names, &r.metrics)
                    .is_empty()
        })
        .count();
    if flagged > 0 {
        out.push(format!(
            "{flagged} of {n} evaluations raised manoeuvre validity warnings (see the `warnings` column of evaluations.csv)"
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::fraction;

    #[test]
    fn fraction_is_linear_or_logarithmic() {
        approx::assert_relative_eq!(fraction(2.5, 0.0, 10.0, false), 0.25);
        approx::assert_relative_eq!(fraction(10.0, 1.0, 100.0, true), 0.5, epsilon = 1e-12);
    }
}
