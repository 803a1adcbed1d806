//! Phase averaging (docs/model.md §8.2): a manoeuvre whose execute falls at an arbitrary point
//! of a tail beat is run with its execute at N instants spread evenly over one beat, and its
//! metrics are the means over the runs (the overshoots also with their range).

use crate::error::{ParamError, SimError};
use crate::model::vehicle::Vehicle;
use crate::sim::Trajectory;

/// Delays of the execute instant that spread it over one beat period: k T/N for
/// k = 0 … N − 1 (s); `[0]` for a propulsor without a beat or N = 1.
#[must_use]
pub fn execute_delays_s<V: Vehicle>(v: &V, phases: usize) -> Vec<f64> {
    match v.oscillation_period_s(1.0) {
        Some(period) if phases > 1 => (0..phases)
            .map(|k| period * k as f64 / phases as f64)
            .collect(),
        _ => vec![0.0],
    }
}

/// Runs `once` at every execute delay; its first trajectory and every run's metrics. A failed
/// phase fails the manoeuvre, naming the phase (the first failing phase in order).
///
/// Inside a rayon pool (a study's evaluator) the phases run as separate tasks, so that an idle
/// thread at the end of a batch takes phases of a design still running instead of waiting
/// for it; the results are combined in phase order, so they do not depend on the thread
/// count. Outside a pool (a single run on the calling thread) they run in order and stop at
/// the first failure.
pub(super) fn over_phases<M: Send>(
    delays: &[f64],
    once: impl Fn(f64) -> Result<(M, Trajectory), SimError> + Sync,
) -> Result<(Vec<M>, Trajectory), SimError> {
    use rayon::prelude::*;
    let name = |k: usize, e: SimError| match e {
        SimError::Param(p) if delays.len() > 1 => SimError::Param(ParamError {
            reason: format!("{} (execute phase {k} of {})", p.reason, delays.len()),
            ..p
        }),
        other => other,
    };
    // Each phase's metrics, and the trajectory of the first phase only.
    let run = |k: usize, d: f64| -> Result<(M, Option<Trajectory>), SimError> {
        let (m, t) = once(d).map_err(|e| name(k, e))?;
        Ok((m, (k == 0).then_some(t)))
    };
    let runs: Vec<(M, Option<Trajectory>)> =
        if delays.len() > 1 && rayon::current_thread_index().is_some() {
            let all: Vec<_> = delays
                .par_iter()
                .enumerate()
                .with_max_len(1)
                .map(|(k, &d)| run(k, d))
                .collect();
            all.into_iter().collect::<Result<_, _>>()?
        } else {
            delays
                .iter()
                .enumerate()
                .map(|(k, &d)| run(k, d))
                .collect::<Result<_, _>>()?
        };
    let mut metrics = Vec::with_capacity(runs.len());
    let mut first = None;
    for (m, t) in runs {
        metrics.push(m);
        first = first.or(t);
    }
    Ok((metrics, first.unwrap_or_default()))
}

/// Mean of `f` over `runs`.
pub(super) fn mean_by<M>(runs: &[M], f: impl Fn(&M) -> f64) -> f64 {
    runs.iter().map(&f).sum::<f64>() / runs.len() as f64
}

/// Smallest and largest `f` over `runs`.
pub(super) fn range_by<M>(runs: &[M], f: impl Fn(&M) -> f64) -> (f64, f64) {
    runs.iter()
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
}
