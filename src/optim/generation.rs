//! The ask/tell bookkeeping the batched methods share: [`Pending`], the batch handed out and
//! not yet told (every sampler and population method keeps one), and [`Generations`], the
//! budget, the initial population and the generation count of a population method
//! (differential evolution, NSGA-II).
//!
//! The methods keep only their own search state; the rules of the protocol live here once:
//! asking again before telling hands out the pending batch unchanged, a `tell` must bring as
//! many outcomes as the last `ask` handed out points, and no more points are asked than the
//! budget allows.

use super::doe::{fit_point, initial_population};
use super::types::{OptimError, Point, Space, StudyRng};

/// The batch handed out by the last `ask` that is still waiting for its outcomes, if any.
#[derive(Debug, Clone, Default)]
pub(crate) struct Pending(Option<Vec<Point>>);

impl Pending {
    /// A copy of the batch waiting for its outcomes, which a repeated `ask` hands out again;
    /// `None` when every batch handed out was told.
    pub(crate) fn again(&self) -> Option<Vec<Point>> {
        self.0.clone()
    }

    /// Records `batch` as handed out and waiting for its outcomes, and returns it.
    pub(crate) fn hand_out(&mut self, batch: Vec<Point>) -> Vec<Point> {
        self.0 = Some(batch.clone());
        batch
    }

    /// The waiting batch, now told with `told` outcomes; `None` when nothing was waiting (and
    /// `told` is 0).
    ///
    /// # Errors
    /// [`OptimError::Mismatch`] when `told` differs from the size of the waiting batch (0
    /// when none); the batch then keeps waiting.
    pub(crate) fn take(&mut self, told: usize) -> Result<Option<Vec<Point>>, OptimError> {
        let asked = self.0.as_ref().map_or(0, Vec::len);
        if asked != told {
            return Err(OptimError::Mismatch { asked, told });
        }
        Ok(self.0.take())
    }
}

/// What the next `ask` of a population method hands out, as decided by [`Generations::ask`].
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Ask {
    /// This batch, already recorded as handed out: the pending batch again, the initial
    /// population, or nothing once the budget is spent.
    Ready(Vec<Point>),
    /// A generation of this many offspring (at least 1, at most the population size), which
    /// the method makes and hands out through [`Generations::hand_out`], or an empty batch
    /// when it cannot evolve.
    Offspring(usize),
}

/// The ask/tell bookkeeping of a population method run in generations under a budget of
/// points: the baseline points of its initial population, how many points were asked, the
/// pending batch, and how many batches were told.
///
/// The first `ask` is the initial population: a Latin hypercube of the population size whose
/// first members are the baseline points ([`initial_population`]). Every later `ask` is one
/// generation of offspring made by the method. Each batch is cut to what is left of the
/// budget.
#[derive(Debug, Clone)]
pub(crate) struct Generations {
    size: usize,
    budget: usize,
    asked: usize,
    initial: Vec<Point>,
    started: bool,
    pending: Pending,
    told: usize,
}

impl Generations {
    /// Bookkeeping of a population of `size` members that may ask for `budget` points.
    pub(crate) fn new(size: usize, budget: usize) -> Self {
        Self {
            size,
            budget,
            asked: 0,
            initial: Vec::new(),
            started: false,
            pending: Pending::default(),
            told: 0,
        }
    }

    /// Places `point`, fitted to `space` ([`fit_point`]), in the initial population after
    /// the points placed before; ignored once the population is full or the first `ask` has
    /// been made.
    pub(crate) fn add_initial(&mut self, space: &Space, point: &Point) {
        if !self.started && self.initial.len() < self.size {
            self.initial.push(fit_point(space, point));
        }
    }

    /// Number of points asked so far (at most the budget).
    pub(crate) fn asked(&self) -> usize {
        self.asked
    }

    /// Number of batches told (the initial population counts as generation 1).
    pub(crate) fn told(&self) -> usize {
        self.told
    }

    /// What the next `ask` hands out; the initial population is drawn from `rng` over
    /// `space` on the first call.
    pub(crate) fn ask(&mut self, space: &Space, rng: &mut StudyRng) -> Ask {
        if let Some(batch) = self.pending.again() {
            return Ask::Ready(batch);
        }
        let remaining = self.budget - self.asked;
        if remaining == 0 {
            return Ask::Ready(Vec::new());
        }
        if self.started {
            return Ask::Offspring(self.size.min(remaining));
        }
        self.started = true;
        let mut points = initial_population(space, self.size, &self.initial, rng);
        points.truncate(remaining);
        Ask::Ready(self.hand_out(points))
    }

    /// Records the offspring `batch` (of the size [`Ask::Offspring`] asked for) as handed out,
    /// and returns it.
    pub(crate) fn hand_out(&mut self, batch: Vec<Point>) -> Vec<Point> {
        self.asked += batch.len();
        self.pending.hand_out(batch)
    }

    /// The pending batch, now told with `told` outcomes, which counts one generation; `None`
    /// when nothing was pending (and `told` is 0).
    ///
    /// # Errors
    /// [`OptimError::Mismatch`] when `told` differs from the size of the pending batch.
    pub(crate) fn tell(&mut self, told: usize) -> Result<Option<Vec<Point>>, OptimError> {
        let batch = self.pending.take(told)?;
        if batch.is_some() {
            self.told += 1;
        }
        Ok(batch)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::types::rng_from;

    fn points(n: usize) -> Vec<Point> {
        #[allow(clippy::cast_precision_loss)]
        (0..n)
            .map(|i| Point::continuous(vec![i as f64 / 10.0]))
            .collect()
    }

    #[test]
    fn pending_repeats_the_batch_and_checks_the_tell_count() {
        let mut pending = Pending::default();
        assert_eq!(pending.again(), None);
        assert_eq!(pending.take(0), Ok(None));
        assert_eq!(
            pending.take(2),
            Err(OptimError::Mismatch { asked: 0, told: 2 })
        );
        assert_eq!(pending.hand_out(points(3)), points(3));
        assert_eq!(pending.again(), Some(points(3)));
        assert_eq!(
            pending.take(2),
            Err(OptimError::Mismatch { asked: 3, told: 2 })
        );
        // A refused tell leaves the batch waiting.
        assert_eq!(pending.again(), Some(points(3)));
        assert_eq!(pending.take(3), Ok(Some(points(3))));
        assert_eq!(pending.again(), None);
    }

    #[test]
    fn the_initial_population_comes_first_with_its_baseline_points() {
        let space = Space {
            continuous: vec![crate::optim::types::Continuous::Real; 2],
            categorical: vec![3],
        };
        let mut generations = Generations::new(6, 100);
        let baseline = Point {
            unit: vec![0.25, 1.5],
            level: vec![7],
        };
        generations.add_initial(&space, &baseline);
        let mut rng = rng_from(1, 2);
        let Ask::Ready(first) = generations.ask(&space, &mut rng) else {
            panic!("the first ask is the initial population");
        };
        assert_eq!(first.len(), 6);
        assert_eq!(first[0], fit_point(&space, &baseline));
        // The same Latin hypercube as the population methods drew before.
        let mut rng = rng_from(1, 2);
        assert_eq!(
            first[1..],
            initial_population(&space, 6, &[], &mut rng)[1..]
        );
        // Asking again before telling repeats it; baseline points are now ignored.
        generations.add_initial(&space, &Point::continuous(vec![0.5, 0.5]));
        assert_eq!(generations.ask(&space, &mut rng), Ask::Ready(first.clone()));
        assert_eq!(generations.asked(), 6);
        assert_eq!(generations.told(), 0);
        assert_eq!(generations.tell(6), Ok(Some(first)));
        assert_eq!(generations.told(), 1);
    }

    #[test]
    fn baseline_points_fill_at_most_the_population() {
        let space = Space::real(1);
        let mut generations = Generations::new(4, 100);
        for i in 0..6 {
            #[allow(clippy::cast_precision_loss)]
            generations.add_initial(&space, &Point::continuous(vec![i as f64 / 10.0]));
        }
        let mut rng = rng_from(3, 4);
        assert_eq!(generations.ask(&space, &mut rng), Ask::Ready(points(4)));
    }

    #[test]
    fn generations_are_cut_to_the_budget() {
        let space = Space::real(1);
        let mut generations = Generations::new(4, 10);
        let mut rng = rng_from(5, 6);
        let mut sizes = Vec::new();
        loop {
            let batch = match generations.ask(&space, &mut rng) {
                Ask::Ready(batch) => batch,
                Ask::Offspring(count) => {
                    // Re-asking before handing out asks for the same generation.
                    assert_eq!(generations.ask(&space, &mut rng), Ask::Offspring(count));
                    generations.hand_out(points(count))
                }
            };
            if batch.is_empty() {
                break;
            }
            assert_eq!(
                generations.tell(batch.len() + 1),
                Err(OptimError::Mismatch {
                    asked: batch.len(),
                    told: batch.len() + 1
                })
            );
            assert_eq!(generations.tell(batch.len()), Ok(Some(batch.clone())));
            sizes.push(batch.len());
        }
        assert_eq!(sizes, vec![4, 4, 2]);
        assert_eq!(generations.asked(), 10);
        assert_eq!(generations.told(), 3);
        assert_eq!(generations.tell(0), Ok(None));
        assert_eq!(generations.told(), 3);
        // A budget below the population size cuts the initial population.
        let mut small = Generations::new(4, 3);
        let Ask::Ready(first) = small.ask(&space, &mut rng) else {
            panic!("the first ask is the initial population");
        };
        assert_eq!(first.len(), 3);
    }
}
