//! Design-of-experiments samplers and the sensitivity measures computed from their results.
//!
//! Every sampler is an [`Optimiser`] that ignores the outcomes it is told: it hands out its
//! points in batches of at most [`BATCH`] and then an empty batch. Asking again before telling
//! returns the same pending batch (nothing is skipped or drawn twice), so a driver that
//! replays a journal sees the same sequence.
//!
//! - [`LatinHypercube`]: McKay, Beckman & Conover (1979).
//! - [`Sobol`]: Sobol' (1967) low-discrepancy sequence in Gray-code order (Antonov & Saleev
//!   1979) with the direction numbers of Joe & Kuo (2008), optionally with a random digital
//!   shift.
//! - [`Grid`]: full factorial.
//! - [`Morris`]: elementary-effects screening (Morris 1991), analysed by [`morris_indices`]
//!   with the μ* of Campolongo, Cariboni & Saltelli (2007).
//! - [`standardised_regression_coefficients`]: linear-regression sensitivity (Saltelli et
//!   al. 2008, *Global Sensitivity Analysis: The Primer*, ch. 1).
//!
//! This file holds what the samplers share: the batching of their points (each sampler
//! implements the crate-private `Design` trait, and one implementation here makes every
//! `Design` an [`Optimiser`]), the level checks, the permutation helpers and [`fit_point`]. Each sampler lives in a file of its own and is re-exported
//! here, so `crate::optim::doe::Grid` and the like are the paths to use.

use rand::Rng;

use super::generation::Pending;
use super::types::{Continuous, OptimError, Optimiser, Outcome, Point, Space, StudyRng};

mod grid;
mod latin_hypercube;
mod morris;
mod regression;
mod sobol;

pub use grid::{Grid, MAX_GRID_POINTS};
pub(crate) use latin_hypercube::initial_population;
pub use latin_hypercube::{latin_hypercube_points, LatinHypercube};
pub use morris::{morris_indices, Morris, MorrisIndex, DEFAULT_MORRIS_LEVELS};
pub use regression::standardised_regression_coefficients;
pub use sobol::{Sobol, SOBOL_MAX_DIMENSIONS};

/// Largest batch a sampler hands out in one `ask`.
pub const BATCH: usize = 64;

/// The ask/tell bookkeeping of a sampler: how many of its `total` points were handed out and
/// the batch awaiting its outcomes.
#[derive(Debug, Clone)]
struct Batches {
    total: usize,
    served: usize,
    pending: Pending,
}

impl Batches {
    /// Bookkeeping for a design of `total` points, none handed out yet.
    fn new(total: usize) -> Self {
        Self {
            total,
            served: 0,
            pending: Pending::default(),
        }
    }
}

/// A sampler whose points are fixed by its settings and handed out in batches of at most
/// [`BATCH`], in order, whatever outcomes it is told. Every `Design` is an [`Optimiser`]
/// through the one implementation below, so the samplers share their ask/tell behaviour.
trait Design: Send {
    /// Method name for reports.
    const NAME: &'static str;

    /// The sampler's batch bookkeeping.
    fn batches(&mut self) -> &mut Batches;

    /// Points `start..start + count` of the design, in the order they are asked. Called once
    /// per batch, for consecutive ranges from 0, with `count` ≥ 1.
    fn make(&mut self, start: usize, count: usize) -> Vec<Point>;
}

impl<D: Design> Optimiser for D {
    fn name(&self) -> &'static str {
        D::NAME
    }

    /// The pending batch again if it was not told yet; else the next at most [`BATCH`] points
    /// of the design; empty when all were handed out.
    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        if let Some(batch) = self.batches().pending.again() {
            return Ok(batch);
        }
        let Batches { total, served, .. } = *self.batches();
        let count = (total - served).min(BATCH);
        if count == 0 {
            return Ok(Vec::new());
        }
        let batch = self.make(served, count);
        let batches = self.batches();
        batches.served += count;
        Ok(batches.pending.hand_out(batch))
    }

    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        self.batches().pending.take(outcomes.len()).map(|_| ())
    }
}

/// Refuses, for `method`, a space with a categorical or integer gene of 0 levels.
fn check_levels(method: &'static str, space: &Space) -> Result<(), OptimError> {
    if let Some(g) = space.categorical.iter().position(|&k| k == 0) {
        return Err(OptimError::Unsupported {
            method,
            what: format!("categorical gene {g} with 0 levels"),
        });
    }
    if let Some(g) = space
        .continuous
        .iter()
        .position(|c| matches!(c, Continuous::Integer(0)))
    {
        return Err(OptimError::Unsupported {
            method,
            what: format!("integer gene {g} with 0 levels"),
        });
    }
    Ok(())
}

/// A uniformly random permutation of `0..n` (Fisher–Yates).
fn permutation(n: usize, rng: &mut StudyRng) -> Vec<usize> {
    let mut p: Vec<usize> = (0..n).collect();
    shuffle(&mut p, rng);
    p
}

/// Shuffles `v` in place into a uniformly random order (Fisher–Yates).
fn shuffle<T>(v: &mut [T], rng: &mut StudyRng) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// `point` fitted to `space`, for baseline designs given to the population methods:
/// missing or NaN genes become 0.5, values are clamped to [0, 1], levels to the gene's range,
/// and surplus entries are dropped.
#[must_use]
pub fn fit_point(space: &Space, point: &Point) -> Point {
    let unit = (0..space.n_continuous())
        .map(|g| match point.unit.get(g) {
            Some(u) if !u.is_nan() => u.clamp(0.0, 1.0),
            _ => 0.5,
        })
        .collect();
    let level = space
        .categorical
        .iter()
        .enumerate()
        .map(|(g, &k)| {
            point
                .level
                .get(g)
                .copied()
                .unwrap_or(0)
                .min(k.saturating_sub(1))
        })
        .collect();
    Point { unit, level }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every point `method` hands out, asking and telling (with dummy outcomes) until it
    /// returns an empty batch; checks that no batch exceeds [`BATCH`].
    pub(super) fn drain(method: &mut dyn Optimiser) -> Vec<Point> {
        let mut all = Vec::new();
        loop {
            let batch = method.ask().unwrap();
            if batch.is_empty() {
                return all;
            }
            assert!(batch.len() <= BATCH);
            let outcomes = vec![Outcome::scalar(0.0); batch.len()];
            method.tell(&outcomes).unwrap();
            all.extend(batch);
        }
    }

    #[test]
    fn samplers_batch_at_most_64_and_check_tell_counts() {
        let mut lhs = LatinHypercube::new(Space::real(2), 150, 3).unwrap();
        let first = lhs.ask().unwrap();
        assert_eq!(first.len(), 64);
        // Asking again before telling repeats the pending batch.
        assert_eq!(lhs.ask().unwrap(), first);
        assert_eq!(
            lhs.tell(&[Outcome::scalar(1.0)]),
            Err(OptimError::Mismatch { asked: 64, told: 1 })
        );
        lhs.tell(&vec![Outcome::scalar(f64::NAN); 64]).unwrap();
        assert_eq!(lhs.ask().unwrap().len(), 64);
        lhs.tell(&vec![Outcome::scalar(f64::INFINITY); 64]).unwrap();
        assert_eq!(lhs.ask().unwrap().len(), 22);
        lhs.tell(&vec![Outcome::scalar(0.0); 22]).unwrap();
        assert!(lhs.ask().unwrap().is_empty());
        assert!(lhs.tell(&[]).is_ok());
        assert_eq!(
            lhs.tell(&[Outcome::scalar(0.0)]),
            Err(OptimError::Mismatch { asked: 0, told: 1 })
        );
    }
}
