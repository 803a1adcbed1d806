//! Differential evolution (Storn & Price 1997, "Differential Evolution – A Simple and
//! Efficient Heuristic for Global Optimization over Continuous Spaces", J. Global Optim.
//! 11:341–359), in ask/tell form, for the unit cube plus categorical genes.
//!
//! - Initial population: a seeded Latin hypercube ([`super::doe::latin_hypercube_points`]),
//!   optionally holding baseline designs ([`DifferentialEvolution::with_initial`]).
//! - Mutation (Storn & Price 1997, the DE/x/y/z scheme): rand/1, best/1 and
//!   current-to-best/1 ([`DeStrategy`]).
//! - Bounds: bounce-back (Price, Storn & Lampinen 2005, *Differential Evolution: A Practical
//!   Approach*): a mutant gene outside [0, 1] is replaced by a uniformly random value
//!   between the base vector's gene and the violated bound, so the population never piles up
//!   on a bound.
//! - Crossover: binomial (Storn & Price 1997), with one gene always from the mutant.
//! - Categorical genes: the mutant takes the base vector's level, or with probability
//!   `categorical_mutation` a uniformly random level; binomial crossover with the target
//!   then applies as for continuous genes. Levels are never obtained by rounding floats.
//! - Selection: the trial replaces its target unless the target is strictly better by Deb's
//!   feasibility rule ([`Outcome::better_than`]; Deb 2000, "An efficient constraint handling
//!   method for genetic algorithms", CMAME 186:311–338).
//!
//! One `ask` is one generation (synchronous DE). The method stops when its budget is spent.
//! NaN objectives or violations count as +∞ (worst); an outcome without objectives counts as
//! objective +∞.
//!
//! The file runs past 600 lines because more than half of it is unit tests (convergence on
//! analytic functions, constraints, failed evaluations, settings), kept next to the method.

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::generation::{Ask, Generations};
use super::types::{rng_from, OptimError, Optimiser, Outcome, Point, Space, StudyRng};

const STREAM_DE: u64 = 0x4445_0001;

/// Mutation strategy, in Storn & Price's DE/x/y/z notation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum DeStrategy {
    /// DE/rand/1/bin: v = x_r1 + F (x_r2 − x_r3) (Storn & Price 1997). Robust default.
    #[default]
    #[serde(rename = "rand/1/bin", alias = "rand1bin")]
    Rand1Bin,
    /// DE/best/1/bin: v = x_best + F (x_r1 − x_r2). Faster, less robust on multimodal problems.
    #[serde(rename = "best/1/bin", alias = "best1bin")]
    Best1Bin,
    /// DE/current-to-best/1/bin: v = x_i + F (x_best − x_i) + F (x_r1 − x_r2).
    #[serde(rename = "current-to-best/1/bin", alias = "current-to-best1bin")]
    CurrentToBest1Bin,
}

/// Settings of [`DifferentialEvolution`], as read from a study's `[optimiser]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DeSettings {
    /// Population size NP; 0 (the default) means 10 × number of genes, at least 4
    /// (Storn & Price 1997 suggest 5n to 10n). Otherwise at least 4.
    pub population: usize,
    /// Differential weight F in (0, 2] (default 0.7).
    pub differential_weight: f64,
    /// Crossover rate CR in [0, 1] (default 0.9).
    pub crossover: f64,
    /// Mutation strategy (default rand/1/bin). In a study file: `"rand/1/bin"`,
    /// `"best/1/bin"` or `"current-to-best/1/bin"`.
    pub strategy: DeStrategy,
    /// Probability that a categorical gene of the mutant takes a uniformly random level
    /// instead of the base vector's, in [0, 1]; `None` (the default) means 1 / (number of
    /// genes, continuous plus categorical).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub categorical_mutation: Option<f64>,
}

impl Default for DeSettings {
    fn default() -> Self {
        Self {
            population: 0,
            differential_weight: 0.7,
            crossover: 0.9,
            strategy: DeStrategy::Rand1Bin,
            categorical_mutation: None,
        }
    }
}

/// Differential evolution in ask/tell form; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct DifferentialEvolution {
    space: Space,
    np: usize,
    f: f64,
    cr: f64,
    strategy: DeStrategy,
    categorical_mutation: f64,
    generations: Generations,
    rng: StudyRng,
    population: Vec<Point>,
    outcomes: Vec<Outcome>,
}

/// The outcome with NaN replaced by +∞, negative violation by 0 and missing objectives by
/// +∞, so that comparisons never panic and failures rank worst.
fn sanitise(o: &Outcome) -> Outcome {
    let fix = |v: f64| if v.is_nan() { f64::INFINITY } else { v };
    let mut objectives: Vec<f64> = o.objectives.iter().map(|&v| fix(v)).collect();
    if objectives.is_empty() {
        objectives.push(f64::INFINITY);
    }
    Outcome {
        objectives,
        violation: fix(o.violation).max(0.0),
        penalised: fix(o.penalised),
    }
}

fn setting(key: &'static str, value: impl ToString, reason: &str) -> OptimError {
    OptimError::Setting {
        key,
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl DifferentialEvolution {
    /// A DE run over `space` that asks for at most `budget` points, drawing from `seed`.
    ///
    /// # Errors
    /// [`OptimError::Setting`] naming the offending key (`population`,
    /// `differential_weight`, `crossover`, `categorical_mutation`);
    /// [`OptimError::Unsupported`] for an empty space or a categorical gene with 0 levels.
    pub fn new(
        space: Space,
        settings: DeSettings,
        budget: usize,
        seed: u64,
    ) -> Result<Self, OptimError> {
        const METHOD: &str = "differential evolution";
        let genes = space.n_continuous() + space.categorical.len();
        if genes == 0 {
            return Err(OptimError::Unsupported {
                method: METHOD,
                what: "an empty design space".into(),
            });
        }
        if let Some(g) = space.categorical.iter().position(|&k| k == 0) {
            return Err(OptimError::Unsupported {
                method: METHOD,
                what: format!("categorical gene {g} with 0 levels"),
            });
        }
        let np = match settings.population {
            0 => (10 * genes).max(4),
            n if n < 4 => return Err(setting("population", n, "at least 4 (or 0 for 10 × genes)")),
            n => n,
        };
        let f = settings.differential_weight;
        if !(f > 0.0 && f <= 2.0) {
            return Err(setting("differential_weight", f, "in (0, 2]"));
        }
        let cr = settings.crossover;
        if !(0.0..=1.0).contains(&cr) {
            return Err(setting("crossover", cr, "in [0, 1]"));
        }
        #[allow(clippy::cast_precision_loss)]
        let categorical_mutation = match settings.categorical_mutation {
            None => 1.0 / genes as f64,
            Some(p) if (0.0..=1.0).contains(&p) => p,
            Some(p) => return Err(setting("categorical_mutation", p, "in [0, 1]")),
        };
        Ok(Self {
            space,
            np,
            f,
            cr,
            strategy: settings.strategy,
            categorical_mutation,
            generations: Generations::new(np, budget),
            rng: rng_from(seed, STREAM_DE),
            population: Vec::new(),
            outcomes: Vec::new(),
        })
    }

    /// Place `point` (e.g. the baseline design) in the initial population, in place of a
    /// Latin-hypercube member. Several calls place several points (at most NP); the point is
    /// fitted to the space (genes clamped to [0, 1], levels to their range). Effective before
    /// the first `ask` only.
    #[must_use]
    pub fn with_initial(mut self, point: Point) -> Self {
        self.generations.add_initial(&self.space, &point);
        self
    }

    /// Population size NP.
    #[must_use]
    pub fn population_size(&self) -> usize {
        self.np
    }

    /// Number of points asked so far (at most the budget).
    #[must_use]
    pub fn asked(&self) -> usize {
        self.generations.asked()
    }

    /// Number of batches told (the initial population counts as generation 1).
    #[must_use]
    pub fn generation(&self) -> usize {
        self.generations.told()
    }

    /// The current population and its (sanitised) outcomes; empty before the initial
    /// population is told.
    #[must_use]
    pub fn population(&self) -> (&[Point], &[Outcome]) {
        (&self.population, &self.outcomes)
    }

    /// The best member of the population by Deb's rule (the first of equals).
    #[must_use]
    pub fn best(&self) -> Option<(&Point, &Outcome)> {
        self.best_index()
            .map(|i| (&self.population[i], &self.outcomes[i]))
    }

    fn best_index(&self) -> Option<usize> {
        let mut best: Option<usize> = None;
        for (i, o) in self.outcomes.iter().enumerate() {
            if best.is_none_or(|b| o.better_than(&self.outcomes[b])) {
                best = Some(i);
            }
        }
        best
    }

    /// `count` distinct indices of `0..np`, none in `exclude`.
    fn distinct(&mut self, count: usize, exclude: &[usize]) -> Vec<usize> {
        let mut chosen: Vec<usize> = Vec::with_capacity(count);
        while chosen.len() < count {
            let r = self.rng.random_range(0..self.np);
            if !exclude.contains(&r) && !chosen.contains(&r) {
                chosen.push(r);
            }
        }
        chosen
    }

    fn trial(&mut self, i: usize, best: usize) -> Point {
        let nc = self.space.n_continuous();
        let f = self.f;
        // (base index for the bounds, categorical donor index, mutant continuous genes)
        let (base, donor, mutant): (usize, usize, Vec<f64>) = match self.strategy {
            DeStrategy::Rand1Bin => {
                let r = self.distinct(3, &[i]);
                let x = &self.population;
                let v = (0..nc)
                    .map(|g| x[r[0]].unit[g] + f * (x[r[1]].unit[g] - x[r[2]].unit[g]))
                    .collect();
                (r[0], r[0], v)
            }
            DeStrategy::Best1Bin => {
                let r = self.distinct(2, &[i]);
                let x = &self.population;
                let v = (0..nc)
                    .map(|g| x[best].unit[g] + f * (x[r[0]].unit[g] - x[r[1]].unit[g]))
                    .collect();
                (best, best, v)
            }
            DeStrategy::CurrentToBest1Bin => {
                let r = self.distinct(2, &[i]);
                let x = &self.population;
                let v = (0..nc)
                    .map(|g| {
                        let xi = x[i].unit[g];
                        xi + f * (x[best].unit[g] - xi) + f * (x[r[0]].unit[g] - x[r[1]].unit[g])
                    })
                    .collect();
                // Bounds bounce towards the target; the categorical donor is the best.
                (i, best, v)
            }
        };
        let genes = nc + self.space.categorical.len();
        let j_rand = self.rng.random_range(0..genes);
        let mut unit = Vec::with_capacity(nc);
        for (g, &v) in mutant.iter().enumerate() {
            let b = self.population[base].unit[g];
            let v = if !v.is_finite() {
                b
            } else if v < 0.0 {
                // Bounce back between the base and the lower bound.
                b - self.rng.random::<f64>() * b
            } else if v > 1.0 {
                b + self.rng.random::<f64>() * (1.0 - b)
            } else {
                v
            };
            let take = g == j_rand || self.rng.random::<f64>() < self.cr;
            unit.push(if take {
                v.clamp(0.0, 1.0)
            } else {
                self.population[i].unit[g]
            });
        }
        let mut level = Vec::with_capacity(self.space.categorical.len());
        for (c, &k) in self.space.categorical.iter().enumerate() {
            let mutated = if self.rng.random::<f64>() < self.categorical_mutation {
                self.rng.random_range(0..k)
            } else {
                self.population[donor].level[c]
            };
            let take = nc + c == j_rand || self.rng.random::<f64>() < self.cr;
            level.push(if take {
                mutated
            } else {
                self.population[i].level[c]
            });
        }
        Point { unit, level }
    }
}

impl Optimiser for DifferentialEvolution {
    fn name(&self) -> &'static str {
        "differential-evolution"
    }

    /// The initial population first, then one generation of trials (target order) per call;
    /// the last batch is truncated to the budget, and an empty batch means finished. Asking
    /// again before telling returns the pending batch unchanged.
    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        let count = match self.generations.ask(&self.space, &mut self.rng) {
            Ask::Ready(batch) => return Ok(batch),
            Ask::Offspring(count) => count,
        };
        // A population cut short by the budget cannot evolve (and the budget is spent).
        if self.population.len() < self.np {
            return Ok(Vec::new());
        }
        let best = self.best_index().unwrap_or(0);
        let batch = (0..count).map(|i| self.trial(i, best)).collect();
        Ok(self.generations.hand_out(batch))
    }

    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        let Some(batch) = self.generations.tell(outcomes.len())? else {
            return Ok(());
        };
        let outcomes = outcomes.iter().map(sanitise);
        if self.population.is_empty() {
            self.population = batch;
            self.outcomes = outcomes.collect();
        } else {
            for (i, (trial, outcome)) in batch.into_iter().zip(outcomes).enumerate() {
                if !self.outcomes[i].better_than(&outcome) {
                    self.population[i] = trial;
                    self.outcomes[i] = outcome;
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::super::types::Continuous;
    use super::*;
    use approx::assert_abs_diff_eq;

    /// Run to the budget; returns the evaluation count at which `done(best)` first held, if
    /// ever. Checks that every asked point lies in the space.
    fn run(
        de: &mut DifferentialEvolution,
        f: &dyn Fn(&Point) -> Outcome,
        done: &dyn Fn(&Point, &Outcome) -> bool,
    ) -> Option<usize> {
        let mut evaluations = 0;
        let mut reached = None;
        loop {
            let batch = de.ask().unwrap();
            if batch.is_empty() {
                return reached;
            }
            for p in &batch {
                assert!(p.unit.iter().all(|u| (0.0..=1.0).contains(u)), "{p:?}");
                assert!(p
                    .level
                    .iter()
                    .zip(&de.space.categorical)
                    .all(|(l, k)| l < k));
            }
            let outcomes: Vec<Outcome> = batch.iter().map(f).collect();
            de.tell(&outcomes).unwrap();
            evaluations += batch.len();
            if reached.is_none() {
                let (p, o) = de.best().unwrap();
                if done(p, o) {
                    reached = Some(evaluations);
                }
            }
        }
    }

    fn sphere(centre: &[f64]) -> impl Fn(&Point) -> Outcome + '_ {
        move |p| {
            Outcome::scalar(
                p.unit
                    .iter()
                    .zip(centre)
                    .map(|(x, c)| (x - c).powi(2))
                    .sum(),
            )
        }
    }

    fn near(centre: &[f64], tol: f64) -> impl Fn(&Point, &Outcome) -> bool + '_ {
        move |p, _| p.unit.iter().zip(centre).all(|(x, c)| (x - c).abs() < tol)
    }

    #[test]
    fn finds_the_shifted_sphere_minimum_with_every_strategy() {
        // Measured evaluations to reach 1e-4 over seeds 0–9: rand/1 2640–3520, best/1
        // 1320–1720, current-to-best/1 1480–1680.
        let centre = [0.3, 0.7, 0.55, 0.2];
        for (strategy, budget) in [
            (DeStrategy::Rand1Bin, 6000),
            (DeStrategy::Best1Bin, 3000),
            (DeStrategy::CurrentToBest1Bin, 4000),
        ] {
            let settings = DeSettings {
                strategy,
                ..DeSettings::default()
            };
            let mut de = DifferentialEvolution::new(Space::real(4), settings, budget, 42).unwrap();
            let reached = run(&mut de, &sphere(&centre), &near(&centre, 1e-4));
            let (best, _) = de.best().unwrap();
            for (x, c) in best.unit.iter().zip(&centre) {
                assert_abs_diff_eq!(*x, *c, epsilon = 1e-4);
            }
            assert!(reached.is_some(), "{strategy:?}");
            assert_eq!(de.asked(), budget);
        }
    }

    fn rosenbrock(p: &Point) -> Outcome {
        // On [−2, 2]^n mapped from the unit cube; minimum 0 at z = 1, i.e. u = 0.75.
        let z: Vec<f64> = p.unit.iter().map(|u| 4.0 * u - 2.0).collect();
        Outcome::scalar(
            z.windows(2)
                .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
                .sum(),
        )
    }

    #[test]
    fn finds_the_rosenbrock_minimum_in_two_to_four_dimensions() {
        // Measured evaluations to reach 1e-3 over seeds 0–9 (default settings): 2-D
        // 580–2500, 3-D 1830–2730, 4-D 3600–6320.
        for (n, budget) in [(2, 4000), (3, 6000), (4, 12_000)] {
            let mut de =
                DifferentialEvolution::new(Space::real(n), DeSettings::default(), budget, 7)
                    .unwrap();
            let target = vec![0.75; n];
            let reached = run(&mut de, &rosenbrock, &near(&target, 1e-3));
            let (best, outcome) = de.best().unwrap();
            for x in &best.unit {
                assert_abs_diff_eq!(*x, 0.75, epsilon = 1e-3);
            }
            assert!(outcome.objectives[0] < 1e-6, "{outcome:?}");
            assert!(reached.is_some(), "n = {n}");
        }
    }

    #[test]
    fn finds_the_right_category_and_its_continuous_optimum() {
        // f(x, c) = (x − t_c)² + offset_c: category 1 at x = 0.8 is best (0.0), category 2
        // is a close second (0.02) at another x.
        let t = [0.2, 0.8, 0.35];
        let offset = [0.3, 0.0, 0.02];
        let f = move |p: &Point| {
            let c = p.level[0];
            Outcome::scalar((p.unit[0] - t[c]).powi(2) + offset[c] + (p.unit[1] - 0.5).powi(2))
        };
        let space = Space {
            continuous: vec![Continuous::Real; 2],
            categorical: vec![3],
        };
        for seed in 0..3 {
            let mut de =
                DifferentialEvolution::new(space.clone(), DeSettings::default(), 1500, seed)
                    .unwrap();
            run(&mut de, &f, &|_, _| false);
            let (best, _) = de.best().unwrap();
            assert_eq!(best.level, vec![1], "seed {seed}");
            assert_abs_diff_eq!(best.unit[0], 0.8, epsilon = 1e-3);
            assert_abs_diff_eq!(best.unit[1], 0.5, epsilon = 1e-3);
        }
    }

    #[test]
    fn ends_feasible_at_the_constrained_optimum() {
        // min (x−0.8)² + (y−0.8)² s.t. x + y ≤ 1: optimum (0.5, 0.5), f = 0.18.
        let f = |p: &Point| {
            let (x, y) = (p.unit[0], p.unit[1]);
            let value = (x - 0.8).powi(2) + (y - 0.8).powi(2);
            let violation = (x + y - 1.0).max(0.0);
            Outcome {
                objectives: vec![value],
                violation,
                penalised: value + 100.0 * violation,
            }
        };
        let mut de = DifferentialEvolution::new(Space::real(2), DeSettings::default(), 3000, 3)
            .unwrap()
            .with_initial(Point::continuous(vec![0.9, 0.9])); // infeasible baseline
        run(&mut de, &f, &|_, _| false);
        let (best, outcome) = de.best().unwrap();
        assert_abs_diff_eq!(outcome.violation, 0.0, epsilon = 0.0);
        assert_abs_diff_eq!(best.unit[0], 0.5, epsilon = 1e-3);
        assert_abs_diff_eq!(best.unit[1], 0.5, epsilon = 1e-3);
        assert_abs_diff_eq!(outcome.objectives[0], 0.18, epsilon = 1e-3);
    }

    fn asked_sequence(seed: u64, generations: usize) -> Vec<Point> {
        let space = Space {
            continuous: vec![Continuous::Real; 3],
            categorical: vec![4],
        };
        let mut de =
            DifferentialEvolution::new(space, DeSettings::default(), 10_000, seed).unwrap();
        let mut all = Vec::new();
        for _ in 0..generations {
            let batch = de.ask().unwrap();
            let outcomes: Vec<Outcome> = batch
                .iter()
                .map(|p| Outcome::scalar(p.unit.iter().sum::<f64>() + p.level[0] as f64))
                .collect();
            de.tell(&outcomes).unwrap();
            all.extend(batch);
        }
        all
    }

    #[test]
    fn is_deterministic_given_the_seed() {
        let a = asked_sequence(5, 6);
        assert_eq!(a.len(), 6 * 40);
        assert_eq!(a, asked_sequence(5, 6));
        assert_ne!(a, asked_sequence(6, 6));
    }

    #[test]
    fn respects_the_budget_and_checks_tell_counts() {
        let settings = DeSettings {
            population: 20,
            ..DeSettings::default()
        };
        let mut de = DifferentialEvolution::new(Space::real(2), settings.clone(), 137, 1).unwrap();
        let mut sizes = Vec::new();
        loop {
            let batch = de.ask().unwrap();
            if batch.is_empty() {
                break;
            }
            assert_eq!(de.ask().unwrap(), batch, "re-ask returns the pending batch");
            assert_eq!(
                de.tell(&[]),
                Err(OptimError::Mismatch {
                    asked: batch.len(),
                    told: 0
                })
            );
            sizes.push(batch.len());
            de.tell(&vec![Outcome::scalar(1.0); batch.len()]).unwrap();
        }
        assert_eq!(sizes, vec![20, 20, 20, 20, 20, 20, 17]);
        assert!(de.ask().unwrap().is_empty());
        // Budget smaller than the population: truncated initial batch, then finished.
        let mut de = DifferentialEvolution::new(Space::real(2), settings, 7, 1).unwrap();
        let batch = de.ask().unwrap();
        assert_eq!(batch.len(), 7);
        de.tell(&vec![Outcome::scalar(1.0); 7]).unwrap();
        assert!(de.ask().unwrap().is_empty());
        assert_eq!(
            de.tell(&[Outcome::scalar(1.0)]),
            Err(OptimError::Mismatch { asked: 0, told: 1 })
        );
    }

    #[test]
    fn survives_failed_and_nan_evaluations() {
        let centre = [0.3, 0.6];
        let f = |p: &Point| {
            if p.unit[0] > 0.8 {
                Outcome {
                    objectives: vec![f64::INFINITY],
                    violation: f64::INFINITY,
                    penalised: f64::INFINITY,
                }
            } else if p.unit[1] > 0.85 {
                Outcome {
                    objectives: vec![f64::NAN],
                    violation: f64::NAN,
                    penalised: f64::NAN,
                }
            } else if p.unit[1] < 0.05 {
                Outcome {
                    objectives: vec![],
                    violation: 0.0,
                    penalised: 0.0,
                }
            } else {
                sphere(&centre)(p)
            }
        };
        let mut de = DifferentialEvolution::new(Space::real(2), DeSettings::default(), 2000, 9)
            .unwrap()
            .with_initial(Point::continuous(vec![0.9, 0.9]));
        run(&mut de, &f, &|_, _| false);
        let (best, outcome) = de.best().unwrap();
        assert!(outcome.objectives[0].is_finite());
        assert_abs_diff_eq!(best.unit[0], 0.3, epsilon = 1e-3);
        assert_abs_diff_eq!(best.unit[1], 0.6, epsilon = 1e-3);
        // NaN trials never displace a finite member.
        let (_, outcomes) = de.population();
        assert!(outcomes.iter().all(|o| o.objectives[0].is_finite()));
    }

    #[test]
    fn places_the_initial_point_and_fits_it_to_the_space() {
        let space = Space {
            continuous: vec![Continuous::Real; 2],
            categorical: vec![3],
        };
        let mut de = DifferentialEvolution::new(space, DeSettings::default(), 100, 0)
            .unwrap()
            .with_initial(Point {
                unit: vec![0.25, 1.5],
                level: vec![7],
            });
        let batch = de.ask().unwrap();
        assert_eq!(batch.len(), 30);
        assert_eq!(
            batch[0],
            Point {
                unit: vec![0.25, 1.0],
                level: vec![2]
            }
        );
    }

    #[test]
    fn bounce_back_never_puts_points_on_a_bound() {
        // Optimum near the corner (0, 1): many mutants leave the cube. Bounce-back puts them
        // between the base and the bound, never on it (clamping would pile points on 0 and
        // 1), and still reaches the optimum.
        let centre = [0.02, 0.98];
        let mut de =
            DifferentialEvolution::new(Space::real(2), DeSettings::default(), 2000, 4).unwrap();
        let mut on_bound = 0;
        let mut near_bound = 0;
        loop {
            let batch = de.ask().unwrap();
            if batch.is_empty() {
                break;
            }
            on_bound += batch
                .iter()
                .filter(|p| p.unit.iter().any(|&u| u <= 0.0 || u >= 1.0))
                .count();
            near_bound += batch
                .iter()
                .filter(|p| p.unit.iter().any(|&u| !(0.01..=0.99).contains(&u)))
                .count();
            let outcomes: Vec<Outcome> = batch.iter().map(sphere(&centre)).collect();
            de.tell(&outcomes).unwrap();
        }
        assert_eq!(on_bound, 0);
        assert!(near_bound > 50, "few trials near the bounds: {near_bound}");
        let (best, _) = de.best().unwrap();
        assert_abs_diff_eq!(best.unit[0], 0.02, epsilon = 1e-4);
        assert_abs_diff_eq!(best.unit[1], 0.98, epsilon = 1e-4);
    }

    #[test]
    fn settings_deserialise_and_validate() {
        let s: DeSettings = toml::from_str(
            "population = 20\nstrategy = \"best/1/bin\"\ncategorical_mutation = 0.2",
        )
        .unwrap();
        assert_eq!(s.population, 20);
        assert_eq!(s.strategy, DeStrategy::Best1Bin);
        assert_eq!(s.categorical_mutation, Some(0.2));
        assert_abs_diff_eq!(s.crossover, 0.9, epsilon = 0.0);
        let back: DeSettings = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        assert!(toml::from_str::<DeSettings>("populaton = 20").is_err());
        assert!(toml::from_str::<DeSettings>("strategy = \"rand/2/exp\"").is_err());

        let bad = |s: DeSettings| DifferentialEvolution::new(Space::real(2), s, 10, 0).unwrap_err();
        let key = |e: OptimError| match e {
            OptimError::Setting { key, .. } => key,
            other => panic!("{other:?}"),
        };
        let d = DeSettings::default;
        assert_eq!(
            key(bad(DeSettings {
                population: 3,
                ..d()
            })),
            "population"
        );
        assert_eq!(
            key(bad(DeSettings {
                differential_weight: 0.0,
                ..d()
            })),
            "differential_weight"
        );
        assert_eq!(
            key(bad(DeSettings {
                differential_weight: f64::NAN,
                ..d()
            })),
            "differential_weight"
        );
        assert_eq!(
            key(bad(DeSettings {
                crossover: 1.1,
                ..d()
            })),
            "crossover"
        );
        assert_eq!(
            key(bad(DeSettings {
                categorical_mutation: Some(-0.1),
                ..d()
            })),
            "categorical_mutation"
        );
        assert!(DifferentialEvolution::new(Space::default(), d(), 10, 0).is_err());
        let de = DifferentialEvolution::new(Space::real(3), d(), 10, 0).unwrap();
        assert_eq!(de.population_size(), 30);
    }
}
