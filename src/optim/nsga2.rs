//! NSGA-II (Deb, Pratap, Agarwal & Meyarivan 2002, "A fast and elitist multiobjective
//! genetic algorithm: NSGA-II", IEEE Trans. Evol. Comput. 6(2):182–197) in ask/tell form, for
//! the unit cube plus categorical genes.
//!
//! - Constraint domination (Deb et al. 2002, §VI, Definition 1): a feasible point dominates
//!   an infeasible one, of two infeasible points the one with the smaller violation
//!   dominates, and two feasible points compare by Pareto dominance.
//! - Fast non-dominated sort (§III-A) and crowding distance (§III-B), both from
//!   [`super::pareto`], crowded binary tournament and the elitist (μ + λ) survival of §III-C.
//! - Variation: simulated binary crossover, SBX (Deb & Agrawal 1995, "Simulated binary
//!   crossover for continuous search space", Complex Systems 9:115–148; the bounded form of
//!   Deb's NSGA-II code, each gene crossed with probability ½), and polynomial mutation (Deb &
//!   Goyal 1996; the bounded form analysed by Deb & Deb 2014), both kept in [0, 1]. Categorical
//!   genes: uniform crossover of the parents' levels and random-reset mutation to a different
//!   level.
//!
//! One `ask` is one generation of offspring. The method stops when its budget is spent.
//! NaN objectives or violations count as +∞ (worst); negative violations as 0 (feasible); an
//! objective missing from a shorter vector counts as +∞.
//!
//! Its unit tests (published test problems ZDT1, BNH and TNK, failed evaluations, operator
//! distributions, settings) are in `nsga2_tests.rs`.

use std::cmp::Ordering;

use rand::Rng;
use serde::{Deserialize, Serialize};

use super::generation::{Ask, Generations};
use super::pareto::{
    clean_violation, crowding_distance, nan_worst, non_dominated_ranks, pareto_front,
};
use super::types::{rng_from, OptimError, Optimiser, Outcome, Point, Space, StudyRng};

const STREAM_NSGA2: u64 = 0x4e53_4732;

/// Settings of [`Nsga2`], as read from a study's `[optimiser]` table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Nsga2Settings {
    /// Population size N: even, at least 4 (default 40). Each generation asks N offspring.
    pub population: usize,
    /// Probability that a pair of parents is crossed, in [0, 1] (default 0.9).
    pub crossover_probability: f64,
    /// SBX distribution index η_c ≥ 0 (default 15): larger keeps children nearer the parents.
    pub crossover_eta: f64,
    /// Per-gene polynomial-mutation probability of continuous genes, in [0, 1]; `None` (the
    /// default) means 1 / (number of continuous genes).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mutation_probability: Option<f64>,
    /// Polynomial-mutation distribution index η_m ≥ 0 (default 20).
    pub mutation_eta: f64,
    /// Per-gene random-reset probability of categorical genes, in [0, 1]; `None` (the
    /// default) means 1 / (number of genes, continuous plus categorical), so that a lone
    /// categorical gene is not reset in every child.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub categorical_mutation: Option<f64>,
}

impl Default for Nsga2Settings {
    fn default() -> Self {
        Self {
            population: 40,
            crossover_probability: 0.9,
            crossover_eta: 15.0,
            mutation_probability: None,
            mutation_eta: 20.0,
            categorical_mutation: None,
        }
    }
}

fn setting(key: &'static str, value: impl ToString, reason: &str) -> OptimError {
    OptimError::Setting {
        key,
        value: value.to_string(),
        reason: reason.into(),
    }
}

/// NSGA-II in ask/tell form; see the [module documentation](self).
#[derive(Debug, Clone)]
pub struct Nsga2 {
    space: Space,
    size: usize,
    crossover_probability: f64,
    crossover_eta: f64,
    mutation_probability: f64,
    mutation_eta: f64,
    categorical_mutation: f64,
    generations: Generations,
    rng: StudyRng,
    population: Vec<Point>,
    outcomes: Vec<Outcome>,
    rank: Vec<usize>,
    crowding: Vec<f64>,
}

/// Objective vectors and violations of `outcomes`, for the free functions.
fn split(outcomes: &[Outcome]) -> (Vec<Vec<f64>>, Vec<f64>) {
    (
        outcomes.iter().map(|o| o.objectives.clone()).collect(),
        outcomes.iter().map(|o| o.violation).collect(),
    )
}

fn sanitise(o: &Outcome) -> Outcome {
    Outcome {
        objectives: o.objectives.iter().map(|&v| nan_worst(v)).collect(),
        violation: clean_violation(o.violation),
        penalised: nan_worst(o.penalised),
    }
}

impl Nsga2 {
    /// An NSGA-II run over `space` that asks for at most `budget` points, drawing from
    /// `seed`.
    ///
    /// # Errors
    /// [`OptimError::Setting`] naming the offending key (`population`,
    /// `crossover_probability`, `crossover_eta`, `mutation_probability`, `mutation_eta`,
    /// `categorical_mutation`); [`OptimError::Unsupported`] for an empty space or a
    /// categorical gene with 0 levels.
    pub fn new(
        space: Space,
        settings: Nsga2Settings,
        budget: usize,
        seed: u64,
    ) -> Result<Self, OptimError> {
        const METHOD: &str = "nsga2";
        if space.n_continuous() + space.categorical.len() == 0 {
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
        let s = settings;
        if s.population < 4 || s.population % 2 == 1 {
            return Err(setting(
                "population",
                s.population,
                "an even number, at least 4",
            ));
        }
        let probability = |key, p: f64| {
            if (0.0..=1.0).contains(&p) {
                Ok(p)
            } else {
                Err(setting(key, p, "a probability in [0, 1]"))
            }
        };
        let eta = |key, e: f64| {
            if e.is_finite() && e >= 0.0 {
                Ok(e)
            } else {
                Err(setting(key, e, "a finite distribution index ≥ 0"))
            }
        };
        #[allow(clippy::cast_precision_loss)]
        let per_gene = |n: usize| 1.0 / n.max(1) as f64;
        Ok(Self {
            crossover_probability: probability("crossover_probability", s.crossover_probability)?,
            crossover_eta: eta("crossover_eta", s.crossover_eta)?,
            mutation_probability: probability(
                "mutation_probability",
                s.mutation_probability
                    .unwrap_or_else(|| per_gene(space.n_continuous())),
            )?,
            mutation_eta: eta("mutation_eta", s.mutation_eta)?,
            categorical_mutation: probability(
                "categorical_mutation",
                s.categorical_mutation
                    .unwrap_or_else(|| per_gene(space.n_continuous() + space.categorical.len())),
            )?,
            space,
            size: s.population,
            generations: Generations::new(s.population, budget),
            rng: rng_from(seed, STREAM_NSGA2),
            population: Vec::new(),
            outcomes: Vec::new(),
            rank: Vec::new(),
            crowding: Vec::new(),
        })
    }

    /// Place `point` (e.g. the baseline design) in the initial population, in place of a
    /// Latin-hypercube member. Several calls place several points (at most N); the point is
    /// fitted to the space (genes clamped to [0, 1], levels to their range). Effective before
    /// the first `ask` only.
    #[must_use]
    pub fn with_initial(mut self, point: Point) -> Self {
        self.generations.add_initial(&self.space, &point);
        self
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

    /// The current (surviving) population and its sanitised outcomes.
    #[must_use]
    pub fn population(&self) -> (&[Point], &[Outcome]) {
        (&self.population, &self.outcomes)
    }

    /// Indices into [`Nsga2::population`] of its feasible non-dominated members.
    #[must_use]
    pub fn front(&self) -> Vec<usize> {
        let (f, v) = split(&self.outcomes);
        pareto_front(&f, &v)
    }

    /// Ranks and crowding distances of the current population.
    fn assess(&mut self) {
        let (f, v) = split(&self.outcomes);
        self.rank = non_dominated_ranks(&f, &v);
        self.crowding = vec![0.0; f.len()];
        let fronts = self.rank.iter().max().map_or(0, |&r| r + 1);
        for r in 0..fronts {
            let members: Vec<usize> = (0..f.len()).filter(|&i| self.rank[i] == r).collect();
            let objs: Vec<Vec<f64>> = members.iter().map(|&i| f[i].clone()).collect();
            for (&i, d) in members.iter().zip(crowding_distance(&objs)) {
                self.crowding[i] = d;
            }
        }
    }

    /// Crowded binary tournament (Deb et al. 2002, §III-C: lower rank, then larger crowding
    /// distance, then a coin toss).
    fn tournament(&mut self) -> usize {
        let n = self.population.len();
        let a = self.rng.random_range(0..n);
        let mut b = self.rng.random_range(0..n - 1);
        if b >= a {
            b += 1;
        }
        let order = self.rank[a]
            .cmp(&self.rank[b])
            .then(self.crowding[b].total_cmp(&self.crowding[a]));
        match order {
            Ordering::Less => a,
            Ordering::Greater => b,
            Ordering::Equal => {
                if self.rng.random::<bool>() {
                    a
                } else {
                    b
                }
            }
        }
    }

    /// SBX of one gene pair in [0, 1] (bounded form of Deb's NSGA-II code, revision 1.1).
    fn sbx(&mut self, x1: f64, x2: f64) -> (f64, f64) {
        if (x1 - x2).abs() <= 1e-14 {
            return (x1, x2);
        }
        let (y1, y2) = if x1 < x2 { (x1, x2) } else { (x2, x1) };
        let eta = self.crossover_eta;
        let u: f64 = self.rng.random();
        let spread = |beta: f64| {
            let alpha = 2.0 - beta.powf(-(eta + 1.0));
            if u <= 1.0 / alpha {
                (u * alpha).powf(1.0 / (eta + 1.0))
            } else {
                (1.0 / (2.0 - u * alpha)).powf(1.0 / (eta + 1.0))
            }
        };
        let betaq = spread(1.0 + 2.0 * y1 / (y2 - y1));
        let c1 = 0.5 * ((y1 + y2) - betaq * (y2 - y1));
        let betaq = spread(1.0 + 2.0 * (1.0 - y2) / (y2 - y1));
        let c2 = 0.5 * ((y1 + y2) + betaq * (y2 - y1));
        let fix = |c: f64, fallback: f64| {
            if c.is_finite() {
                c.clamp(0.0, 1.0)
            } else {
                fallback
            }
        };
        let (c1, c2) = (fix(c1, y1), fix(c2, y2));
        if self.rng.random::<bool>() {
            (c2, c1)
        } else {
            (c1, c2)
        }
    }

    /// Polynomial mutation of one gene in [0, 1] (bounded form, as in Deb's NSGA-II code).
    fn polynomial(&mut self, y: f64) -> f64 {
        let eta = self.mutation_eta;
        let power = 1.0 / (eta + 1.0);
        let u: f64 = self.rng.random();
        let deltaq = if u < 0.5 {
            let xy = 1.0 - y;
            let val = 2.0 * u + (1.0 - 2.0 * u) * xy.powf(eta + 1.0);
            val.powf(power) - 1.0
        } else {
            let xy = y;
            let val = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * xy.powf(eta + 1.0);
            1.0 - val.powf(power)
        };
        let z = y + deltaq;
        if z.is_finite() {
            z.clamp(0.0, 1.0)
        } else {
            y
        }
    }

    fn offspring_pair(&mut self) -> (Point, Point) {
        let a = self.tournament();
        let b = self.tournament();
        let mut c1 = self.population[a].clone();
        let mut c2 = self.population[b].clone();
        if self.rng.random::<f64>() < self.crossover_probability {
            for g in 0..c1.unit.len() {
                if self.rng.random::<bool>() {
                    let (x, y) = self.sbx(c1.unit[g], c2.unit[g]);
                    c1.unit[g] = x;
                    c2.unit[g] = y;
                }
            }
            for g in 0..c1.level.len() {
                if self.rng.random::<bool>() {
                    std::mem::swap(&mut c1.level[g], &mut c2.level[g]);
                }
            }
        }
        for child in [&mut c1, &mut c2] {
            for g in 0..child.unit.len() {
                if self.rng.random::<f64>() < self.mutation_probability {
                    child.unit[g] = self.polynomial(child.unit[g]);
                }
            }
            for (g, &k) in self.space.categorical.iter().enumerate() {
                if k > 1 && self.rng.random::<f64>() < self.categorical_mutation {
                    // A uniformly random level other than the current one.
                    let r = self.rng.random_range(0..k - 1);
                    child.level[g] = if r >= child.level[g] { r + 1 } else { r };
                }
            }
        }
        (c1, c2)
    }
}

impl Optimiser for Nsga2 {
    fn name(&self) -> &'static str {
        "nsga2"
    }

    /// The initial population first, then N offspring per call; the last batch is truncated
    /// to the budget, and an empty batch means finished. Asking again before telling returns
    /// the pending batch unchanged.
    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        let count = match self.generations.ask(&self.space, &mut self.rng) {
            Ask::Ready(batch) => return Ok(batch),
            Ask::Offspring(count) => count,
        };
        if self.population.len() < 2 {
            return Ok(Vec::new());
        }
        let mut children = Vec::with_capacity(count + 1);
        while children.len() < count {
            let (a, b) = self.offspring_pair();
            children.push(a);
            children.push(b);
        }
        children.truncate(count);
        Ok(self.generations.hand_out(children))
    }

    /// Elitist survival: parents and offspring together, the best N by non-domination rank
    /// and, within the last front admitted, by crowding distance (ties by order).
    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        let Some(batch) = self.generations.tell(outcomes.len())? else {
            return Ok(());
        };
        let mut points = std::mem::take(&mut self.population);
        let mut outs = std::mem::take(&mut self.outcomes);
        points.extend(batch);
        outs.extend(outcomes.iter().map(sanitise));
        let (f, v) = split(&outs);
        let rank = non_dominated_ranks(&f, &v);
        let fronts = rank.iter().max().map_or(0, |&r| r + 1);
        let mut chosen: Vec<usize> = Vec::with_capacity(self.size);
        for r in 0..fronts {
            let mut front: Vec<usize> = (0..points.len()).filter(|&i| rank[i] == r).collect();
            if chosen.len() + front.len() > self.size {
                let objs: Vec<Vec<f64>> = front.iter().map(|&i| f[i].clone()).collect();
                let d = crowding_distance(&objs);
                let mut order: Vec<usize> = (0..front.len()).collect();
                order.sort_by(|&a, &b| d[b].total_cmp(&d[a]).then(a.cmp(&b)));
                front = order
                    .into_iter()
                    .take(self.size - chosen.len())
                    .map(|k| front[k])
                    .collect();
            }
            chosen.extend(front);
            if chosen.len() >= self.size {
                break;
            }
        }
        let mut keep = vec![false; points.len()];
        for &i in &chosen {
            keep[i] = true;
        }
        for (i, (p, o)) in points.into_iter().zip(outs).enumerate() {
            if keep[i] {
                self.population.push(p);
                self.outcomes.push(o);
            }
        }
        self.assess();
        Ok(())
    }
}

#[cfg(test)]
#[path = "nsga2_tests.rs"]
mod tests;
