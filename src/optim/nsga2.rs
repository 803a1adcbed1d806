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
//! The file runs past 600 lines because nearly half of it is unit tests (published test
//! problems ZDT1, BNH and TNK, failed evaluations, operator distributions, settings), kept
//! next to the method.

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
mod tests {
    use super::super::pareto::hypervolume_2d;
    use super::super::types::Continuous;
    use super::*;
    use approx::assert_abs_diff_eq;

    /// Run to the budget, checking every asked point lies in the space.
    fn run(nsga: &mut Nsga2, f: &dyn Fn(&Point) -> Outcome, categorical: &[usize]) -> usize {
        let mut evaluations = 0;
        loop {
            let batch = nsga.ask().unwrap();
            if batch.is_empty() {
                return evaluations;
            }
            for p in &batch {
                assert!(p.unit.iter().all(|u| (0.0..=1.0).contains(u)), "{p:?}");
                assert!(p.level.iter().zip(categorical).all(|(l, k)| l < k));
            }
            evaluations += batch.len();
            let outcomes: Vec<Outcome> = batch.iter().map(f).collect();
            nsga.tell(&outcomes).unwrap();
        }
    }

    fn bi(f1: f64, f2: f64, violation: f64) -> Outcome {
        Outcome {
            objectives: vec![f1, f2],
            violation,
            penalised: f1 + f2 + 1e3 * violation,
        }
    }

    fn zdt1(p: &Point) -> Outcome {
        let x = &p.unit;
        #[allow(clippy::cast_precision_loss)]
        let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
        let f1 = x[0];
        bi(f1, g * (1.0 - (f1 / g).sqrt()), 0.0)
    }

    fn front_hv(nsga: &Nsga2) -> f64 {
        let (_, outcomes) = nsga.population();
        let pts: Vec<[f64; 2]> = nsga
            .front()
            .iter()
            .map(|&i| [outcomes[i].objectives[0], outcomes[i].objectives[1]])
            .collect();
        hypervolume_2d(&pts, [1.1, 1.1])
    }

    #[test]
    fn zdt1_reaches_most_of_the_true_hypervolume() {
        // True front f2 = 1 − √f1: HV((1.1, 1.1)) = 0.1 + 2/3 + 0.11 = 0.8767; the best 40
        // points on it cover 0.8651 (0.8630 evenly spaced in f1). Measured at 6000
        // evaluations over seeds 0–5: n = 10, 0.858–0.861; n = 6, 0.860–0.861.
        let exact = 0.1 + 2.0 / 3.0 + 0.11;
        for (seed, n) in [(1, 10), (2, 6)] {
            let mut nsga =
                Nsga2::new(Space::real(n), Nsga2Settings::default(), 6000, seed).unwrap();
            assert_eq!(run(&mut nsga, &zdt1, &[]), 6000);
            let hv = front_hv(&nsga);
            assert!(hv >= 0.85, "n = {n}: HV = {hv} of {exact}");
            assert!(hv <= exact + 1e-9);
            assert_eq!(
                nsga.front().len(),
                40,
                "the whole population is on the front"
            );
        }
    }

    #[test]
    fn bnh_front_is_feasible_and_converged() {
        // Binh & Korn (1997): x ∈ [0, 5], y ∈ [0, 3] scaled to the unit square, objectives
        // scaled by 1/140 and 1/50. Pareto set: y = x for x ≤ 3, y = 3 for 3 ≤ x ≤ 5.
        let obj = |x: f64, y: f64| {
            [
                (4.0 * x * x + 4.0 * y * y) / 140.0,
                ((x - 5.0).powi(2) + (y - 5.0).powi(2)) / 50.0,
            ]
        };
        let f = move |p: &Point| {
            let (x, y) = (5.0 * p.unit[0], 3.0 * p.unit[1]);
            let g1 = (x - 5.0).powi(2) + y * y - 25.0; // ≤ 0
            let g2 = 7.7 - (x - 8.0).powi(2) - (y + 3.0).powi(2); // ≤ 0
            let [f1, f2] = obj(x, y);
            bi(f1, f2, g1.max(0.0) + g2.max(0.0))
        };
        let truth: Vec<[f64; 2]> = (0..=5000)
            .map(|k| {
                let t = 5.0 * f64::from(k) / 5000.0;
                obj(t, t.min(3.0))
            })
            .collect();
        let mut nsga = Nsga2::new(Space::real(2), Nsga2Settings::default(), 4000, 3)
            .unwrap()
            .with_initial(Point::continuous(vec![0.0, 1.0])); // infeasible
        run(&mut nsga, &f, &[]);
        let (_, outcomes) = nsga.population();
        let front = nsga.front();
        assert_eq!(front.len(), 40);
        // Distance of each front point to the true front in scaled objective space.
        // Measured over seeds 0–5: median ≤ 0.0009, max ≤ 0.026.
        let mut gaps: Vec<f64> = front
            .iter()
            .map(|&i| {
                let o = &outcomes[i];
                assert_abs_diff_eq!(o.violation, 0.0, epsilon = 0.0);
                truth
                    .iter()
                    .map(|q| (o.objectives[0] - q[0]).hypot(o.objectives[1] - q[1]))
                    .fold(f64::INFINITY, f64::min)
            })
            .collect();
        gaps.sort_by(f64::total_cmp);
        assert!(
            gaps[gaps.len() / 2] < 0.002,
            "median gap {}",
            gaps[gaps.len() / 2]
        );
        assert!(
            gaps[gaps.len() - 1] < 0.05,
            "max gap {}",
            gaps[gaps.len() - 1]
        );
        // Spread along the whole front: both ends reached (f1 ∈ [0, 0.971]).
        let f1: Vec<f64> = front.iter().map(|&i| outcomes[i].objectives[0]).collect();
        assert!(f1.iter().copied().fold(f64::INFINITY, f64::min) < 0.01);
        assert!(f1.iter().copied().fold(0.0, f64::max) > 0.95);
    }

    #[test]
    fn tnk_front_lies_on_the_active_constraint() {
        // Tanaka et al. (1995): min (x, y), x, y ∈ [0, π], subject to
        // g1 = x² + y² − 1 − 0.1 cos(16 atan(x/y)) ≥ 0 and (x − ½)² + (y − ½)² ≤ ½. The
        // front lies on g1 = 0. Measured at 6000 evaluations over seeds 0–5: median g1
        // ≤ 0.0032, max ≤ 0.048.
        let g1 = |x: f64, y: f64| x * x + y * y - 1.0 - 0.1 * (16.0 * x.atan2(y)).cos();
        let f = move |p: &Point| {
            let (x, y) = (
                std::f64::consts::PI * p.unit[0],
                std::f64::consts::PI * p.unit[1],
            );
            let c1 = (-g1(x, y)).max(0.0);
            let c2 = ((x - 0.5).powi(2) + (y - 0.5).powi(2) - 0.5).max(0.0);
            bi(x, y, c1 + c2)
        };
        let mut nsga = Nsga2::new(Space::real(2), Nsga2Settings::default(), 6000, 4).unwrap();
        run(&mut nsga, &f, &[]);
        let (_, outcomes) = nsga.population();
        let front = nsga.front();
        assert_eq!(front.len(), 40);
        let mut g: Vec<f64> = front
            .iter()
            .map(|&i| {
                let o = &outcomes[i];
                assert_abs_diff_eq!(o.violation, 0.0, epsilon = 0.0);
                g1(o.objectives[0], o.objectives[1])
            })
            .collect();
        g.sort_by(f64::total_cmp);
        assert!(g[0] >= 0.0);
        assert!(g[g.len() / 2] < 0.01, "median g1 {}", g[g.len() / 2]);
        assert!(g[g.len() - 1] < 0.08, "max g1 {}", g[g.len() - 1]);
    }

    #[test]
    fn mixed_space_picks_the_dominating_category() {
        // Category 2 shifts both objectives down by 0.5 and u1 only adds to f2: the front
        // must use category 2 and u1 → 0. Measured over seeds 0–5: max u1 0.01–0.16.
        let f = |p: &Point| {
            let shift = [0.3, 0.0, -0.5][p.level[0]];
            let x = p.unit[0];
            bi(x + shift, 1.0 - x + shift + p.unit[1], 0.0)
        };
        let space = Space {
            continuous: vec![Continuous::Real; 2],
            categorical: vec![3],
        };
        let mut nsga = Nsga2::new(space, Nsga2Settings::default(), 3000, 6).unwrap();
        run(&mut nsga, &f, &[3]);
        let (points, _) = nsga.population();
        let front = nsga.front();
        assert_eq!(front.len(), 40);
        let mut u1: Vec<f64> = front.iter().map(|&i| points[i].unit[1]).collect();
        u1.sort_by(f64::total_cmp);
        for &i in &front {
            assert_eq!(points[i].level, vec![2]);
        }
        assert!(u1[u1.len() / 2] < 0.02, "median u1 {}", u1[u1.len() / 2]);
        assert!(u1[u1.len() - 1] < 0.25, "max u1 {}", u1[u1.len() - 1]);
    }

    fn asked_sequence(seed: u64) -> Vec<Point> {
        let space = Space {
            continuous: vec![Continuous::Real; 4],
            categorical: vec![3],
        };
        let mut nsga = Nsga2::new(space, Nsga2Settings::default(), 400, seed).unwrap();
        let mut all = Vec::new();
        loop {
            let batch = nsga.ask().unwrap();
            if batch.is_empty() {
                return all;
            }
            let outcomes: Vec<Outcome> = batch.iter().map(zdt1).collect();
            nsga.tell(&outcomes).unwrap();
            all.extend(batch);
        }
    }

    #[test]
    fn is_deterministic_and_respects_the_budget() {
        let a = asked_sequence(8);
        assert_eq!(a.len(), 400);
        assert_eq!(a, asked_sequence(8));
        assert_ne!(a, asked_sequence(9));

        let settings = Nsga2Settings {
            population: 10,
            ..Nsga2Settings::default()
        };
        let mut nsga = Nsga2::new(Space::real(3), settings, 35, 0).unwrap();
        let mut sizes = Vec::new();
        loop {
            let batch = nsga.ask().unwrap();
            if batch.is_empty() {
                break;
            }
            assert_eq!(nsga.ask().unwrap(), batch);
            assert!(matches!(
                nsga.tell(&[]),
                Err(OptimError::Mismatch { told: 0, .. })
            ));
            sizes.push(batch.len());
            let outcomes: Vec<Outcome> = batch.iter().map(zdt1).collect();
            nsga.tell(&outcomes).unwrap();
        }
        assert_eq!(sizes, vec![10, 10, 10, 5]);
        assert_eq!(nsga.population().0.len(), 10);
    }

    #[test]
    fn survives_failed_and_nan_evaluations() {
        let f = |p: &Point| {
            if p.unit[0] > 0.9 {
                bi(f64::INFINITY, f64::INFINITY, f64::INFINITY)
            } else if p.unit[1] > 0.9 {
                bi(f64::NAN, 0.0, f64::NAN)
            } else if p.unit[2] > 0.9 {
                // Too short (f2 missing → +∞) and a negative violation (→ feasible).
                Outcome {
                    objectives: vec![2.0],
                    violation: -1.0,
                    penalised: 0.0,
                }
            } else {
                zdt1(p)
            }
        };
        let mut nsga = Nsga2::new(Space::real(4), Nsga2Settings::default(), 4000, 10).unwrap();
        run(&mut nsga, &f, &[]);
        let (_, outcomes) = nsga.population();
        for &i in &nsga.front() {
            assert!(outcomes[i].objectives.iter().all(|v| v.is_finite()));
            assert_eq!(outcomes[i].objectives.len(), 2);
        }
        assert!(front_hv(&nsga) > 0.8);
    }

    #[test]
    fn sbx_and_polynomial_mutation_have_their_published_distributions() {
        let mut nsga = Nsga2::new(Space::real(1), Nsga2Settings::default(), 10, 0).unwrap();
        let trials = 20_000;
        // Parents symmetric about ½: the bounded SBX is symmetric too, so the children's mean
        // is the parents', and the spread factor β = |c2 − c1| / |p2 − p1| has median ≈ 1
        // (P(β ≤ 1) = 1/α ≈ ½ for η_c = 15, Deb & Agrawal 1995).
        let mut contracting = 0;
        for _ in 0..trials {
            let (c1, c2) = nsga.sbx(0.4, 0.6);
            assert!((0.0..=1.0).contains(&c1) && (0.0..=1.0).contains(&c2));
            assert_abs_diff_eq!(c1 + c2, 1.0, epsilon = 1e-12);
            if (c2 - c1).abs() <= 0.2 {
                contracting += 1;
            }
        }
        let share = f64::from(contracting) / f64::from(trials);
        assert!((0.48..0.52).contains(&share), "P(β ≤ 1) = {share}");
        // Polynomial mutation at ½ with η_m = 20: δ = (2u)^(1/21) − 1 for u < ½, so the
        // median |δ| is 1 − ½^(1/21) = 0.0325, and the mean stays at ½.
        let mut deltas: Vec<f64> = (0..trials).map(|_| nsga.polynomial(0.5) - 0.5).collect();
        let mean = deltas.iter().sum::<f64>() / f64::from(trials);
        assert!(mean.abs() < 0.002, "mean δ = {mean}");
        deltas.iter_mut().for_each(|d| *d = d.abs());
        deltas.sort_by(f64::total_cmp);
        let median = deltas[deltas.len() / 2];
        assert_abs_diff_eq!(median, 1.0 - 0.5_f64.powf(1.0 / 21.0), epsilon = 0.002);
        // Near a bound the mutation stays inside.
        assert!((0..1000).all(|_| (0.0..=1.0).contains(&nsga.polynomial(1e-9))));
        assert!((0..1000).all(|_| (0.0..=1.0).contains(&nsga.polynomial(1.0))));
    }

    #[test]
    fn settings_deserialise_and_validate() {
        let s: Nsga2Settings =
            toml::from_str("population = 20\ncrossover_eta = 10.0\nmutation_probability = 0.2")
                .unwrap();
        assert_eq!(s.population, 20);
        assert_eq!(s.mutation_probability, Some(0.2));
        assert_abs_diff_eq!(s.crossover_eta, 10.0, epsilon = 0.0);
        assert_abs_diff_eq!(s.mutation_eta, 20.0, epsilon = 0.0);
        let back: Nsga2Settings = toml::from_str(&toml::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
        assert!(toml::from_str::<Nsga2Settings>("pop = 20").is_err());
        let key = |s: Nsga2Settings| match Nsga2::new(Space::real(2), s, 10, 0) {
            Err(OptimError::Setting { key, .. }) => key,
            other => panic!("{other:?}"),
        };
        let d = Nsga2Settings::default;
        assert_eq!(
            key(Nsga2Settings {
                population: 41,
                ..d()
            }),
            "population"
        );
        assert_eq!(
            key(Nsga2Settings {
                population: 2,
                ..d()
            }),
            "population"
        );
        assert_eq!(
            key(Nsga2Settings {
                crossover_probability: 1.5,
                ..d()
            }),
            "crossover_probability"
        );
        assert_eq!(
            key(Nsga2Settings {
                crossover_eta: -1.0,
                ..d()
            }),
            "crossover_eta"
        );
        assert_eq!(
            key(Nsga2Settings {
                mutation_probability: Some(f64::NAN),
                ..d()
            }),
            "mutation_probability"
        );
        assert_eq!(
            key(Nsga2Settings {
                mutation_eta: f64::INFINITY,
                ..d()
            }),
            "mutation_eta"
        );
        assert_eq!(
            key(Nsga2Settings {
                categorical_mutation: Some(2.0),
                ..d()
            }),
            "categorical_mutation"
        );
        assert!(Nsga2::new(Space::default(), d(), 10, 0).is_err());
        let baseline = Point::continuous(vec![0.1, 0.9]);
        let mut nsga = Nsga2::new(Space::real(2), d(), 100, 0)
            .unwrap()
            .with_initial(baseline.clone());
        assert_eq!(nsga.ask().unwrap()[0], baseline);
    }
}
