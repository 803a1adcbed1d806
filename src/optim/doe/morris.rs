//! Elementary-effects screening (Morris 1991): the [`Morris`] design of one-at-a-time
//! trajectories and its analysis, [`morris_indices`], with the μ* of Campolongo, Cariboni &
//! Saltelli (2007).

use rand::Rng;

use super::{permutation, Batches, Design};
use crate::optim::types::{rng_from, OptimError, Point, Space};

/// Default number of grid levels of a Morris design (Morris 1991, p = 4).
pub const DEFAULT_MORRIS_LEVELS: usize = 4;

const STREAM_MORRIS: u64 = 0x4d4f_5252;

/// Morris (1991) one-at-a-time screening design on a p-level grid {0, 1/(p−1), …, 1}.
///
/// Each of the `trajectories` trajectories has n + 1 points. A base value x*ᵢ is drawn from
/// the grid values with x*ᵢ + Δ ≤ 1, Δ = p / (2(p − 1)) (Morris 1991); each gene gets a
/// random direction: it starts at x*ᵢ and moves up by Δ, or starts at x*ᵢ + Δ and moves down;
/// the genes move one at a time in a random order (the randomised orientation matrix B* of
/// Morris 1991 / Campolongo et al. 2007). Trajectories follow one another in the
/// asked order, which [`morris_indices`] relies on.
///
/// Only continuous genes; an integer gene is moved in unit coordinates like a real one, so
/// a step that the study maps to the same level shows a zero effect.
#[derive(Debug, Clone)]
pub struct Morris {
    points: Vec<Point>,
    delta: f64,
    batches: Batches,
}

impl Morris {
    /// A design of `trajectories` trajectories on a `levels`-level grid
    /// ([`DEFAULT_MORRIS_LEVELS`] = 4 is Morris's choice), drawn from `seed`.
    ///
    /// # Errors
    /// [`OptimError::Unsupported`] for categorical genes or a space without continuous genes;
    /// [`OptimError::Setting`] for `levels` odd or below 2, or `trajectories` = 0.
    pub fn new(
        space: Space,
        trajectories: usize,
        levels: usize,
        seed: u64,
    ) -> Result<Self, OptimError> {
        if !space.categorical.is_empty() {
            return Err(OptimError::Unsupported {
                method: "morris",
                what: "categorical genes".into(),
            });
        }
        let n = space.n_continuous();
        if n == 0 {
            return Err(OptimError::Unsupported {
                method: "morris",
                what: "a space without continuous genes".into(),
            });
        }
        if levels < 2 || levels % 2 == 1 {
            return Err(OptimError::Setting {
                key: "levels",
                value: levels.to_string(),
                reason: "an even number of grid levels, at least 2".into(),
            });
        }
        if trajectories == 0 {
            return Err(OptimError::Setting {
                key: "trajectories",
                value: "0".into(),
                reason: "at least 1 trajectory".into(),
            });
        }
        #[allow(clippy::cast_precision_loss)]
        let (p, step) = (levels as f64, (levels - 1) as f64);
        let delta = p / (2.0 * step);
        let mut rng = rng_from(seed, STREAM_MORRIS);
        let mut points = Vec::with_capacity(trajectories * (n + 1));
        for _ in 0..trajectories {
            // Base grid value j/(p−1) with j ∈ 0..p/2, so that j/(p−1) + Δ ≤ 1.
            #[allow(clippy::cast_precision_loss)]
            let base: Vec<f64> = (0..n)
                .map(|_| rng.random_range(0..levels / 2) as f64 / step)
                .collect();
            let up: Vec<bool> = (0..n).map(|_| rng.random::<bool>()).collect();
            let order = permutation(n, &mut rng);
            let mut x: Vec<f64> = base
                .iter()
                .zip(&up)
                .map(|(&b, &u)| if u { b } else { (b + delta).min(1.0) })
                .collect();
            points.push(Point::continuous(x.clone()));
            for &g in &order {
                x[g] = if up[g] {
                    (base[g] + delta).min(1.0)
                } else {
                    base[g]
                };
                points.push(Point::continuous(x.clone()));
            }
        }
        let total = points.len();
        Ok(Self {
            points,
            delta,
            batches: Batches::new(total),
        })
    }

    /// The step Δ = p / (2(p − 1)) in unit coordinates.
    #[must_use]
    pub fn delta(&self) -> f64 {
        self.delta
    }

    /// The whole design, trajectory after trajectory.
    #[must_use]
    pub fn points(&self) -> &[Point] {
        &self.points
    }
}

impl Design for Morris {
    const NAME: &'static str = "morris";

    fn batches(&mut self) -> &mut Batches {
        &mut self.batches
    }

    fn make(&mut self, start: usize, count: usize) -> Vec<Point> {
        self.points[start..start + count].to_vec()
    }
}

/// Elementary-effect statistics of one gene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MorrisIndex {
    /// Mean elementary effect μ (Morris 1991). NaN without effects.
    pub mu: f64,
    /// Mean absolute elementary effect μ* (Campolongo, Cariboni & Saltelli 2007),
    /// the screening measure of importance. NaN without effects.
    pub mu_star: f64,
    /// Sample standard deviation σ of the elementary effects (n − 1 denominator): large for
    /// a gene with interactions or a nonlinear effect. NaN with fewer than 2 effects.
    pub sigma: f64,
    /// Number of finite elementary effects used.
    pub effects: usize,
}

/// Morris elementary-effect indices of `n_genes` genes from a [`Morris`] design.
///
/// `points` are in the order the sampler produced them (trajectory after trajectory, n + 1
/// points each) and `outputs` the scalar output of each point. Each consecutive pair within a
/// trajectory gives the elementary effect dᵢ = (y₂ − y₁)/(x₂ᵢ − x₁ᵢ) of the one gene i that
/// changed (x₂ᵢ − x₁ᵢ = ±Δ, unit-interval coordinates; Morris 1991). Pairs with a
/// non-finite output, or that do not differ in exactly one gene, are skipped. A trailing
/// incomplete trajectory contributes its pairs; surplus points or outputs are ignored.
#[must_use]
pub fn morris_indices(n_genes: usize, points: &[Point], outputs: &[f64]) -> Vec<MorrisIndex> {
    let mut effects: Vec<Vec<f64>> = vec![Vec::new(); n_genes];
    let n = points.len().min(outputs.len());
    let per = n_genes + 1;
    for start in (0..n).step_by(per.max(1)) {
        let end = (start + per).min(n);
        for k in start + 1..end {
            let (a, b) = (&points[k - 1], &points[k]);
            let (ya, yb) = (outputs[k - 1], outputs[k]);
            if !ya.is_finite() || !yb.is_finite() {
                continue;
            }
            let genes = n_genes.min(a.unit.len()).min(b.unit.len());
            let mut changed = (0..genes).filter(|&g| (b.unit[g] - a.unit[g]).abs() > 1e-12);
            let (Some(g), None) = (changed.next(), changed.next()) else {
                continue;
            };
            let effect = (yb - ya) / (b.unit[g] - a.unit[g]);
            if effect.is_finite() {
                effects[g].push(effect);
            }
        }
    }
    effects
        .iter()
        .map(|e| {
            #[allow(clippy::cast_precision_loss)]
            let m = e.len() as f64;
            let (mu, mu_star) = if e.is_empty() {
                (f64::NAN, f64::NAN)
            } else {
                (
                    e.iter().sum::<f64>() / m,
                    e.iter().map(|d| d.abs()).sum::<f64>() / m,
                )
            };
            let sigma = if e.len() < 2 {
                f64::NAN
            } else {
                (e.iter().map(|d| (d - mu).powi(2)).sum::<f64>() / (m - 1.0)).sqrt()
            };
            MorrisIndex {
                mu,
                mu_star,
                sigma,
                effects: e.len(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::tests::drain;
    use super::*;
    use crate::optim::types::Continuous;
    use approx::assert_abs_diff_eq;

    #[test]
    fn morris_trajectories_move_one_gene_by_delta() {
        let n = 5;
        let mut morris = Morris::new(Space::real(n), 7, 4, 3).unwrap();
        assert_abs_diff_eq!(morris.delta(), 2.0 / 3.0, epsilon = 1e-15);
        let points = drain(&mut morris);
        assert_eq!(points.len(), 7 * (n + 1));
        for traj in points.chunks(n + 1) {
            let mut moved = vec![false; n];
            for pair in traj.windows(2) {
                let diffs: Vec<usize> = (0..n)
                    .filter(|&g| (pair[1].unit[g] - pair[0].unit[g]).abs() > 1e-12)
                    .collect();
                assert_eq!(diffs.len(), 1);
                let g = diffs[0];
                assert!(!moved[g]);
                moved[g] = true;
                assert_abs_diff_eq!(
                    (pair[1].unit[g] - pair[0].unit[g]).abs(),
                    2.0 / 3.0,
                    epsilon = 1e-12
                );
            }
            for p in traj {
                for &u in &p.unit {
                    // On the 4-level grid {0, 1/3, 2/3, 1}.
                    assert!((0.0..=1.0).contains(&u));
                    assert_abs_diff_eq!((u * 3.0).round(), u * 3.0, epsilon = 1e-12);
                }
            }
        }
    }

    #[test]
    fn morris_on_a_linear_function_gives_exact_effects() {
        let a = [2.0, -3.0, 0.5, 0.0];
        let morris = Morris::new(Space::real(4), 10, 4, 8).unwrap();
        let points = morris.points().to_vec();
        let y: Vec<f64> = points
            .iter()
            .map(|p| p.unit.iter().zip(&a).map(|(x, c)| x * c).sum())
            .collect();
        let idx = morris_indices(4, &points, &y);
        for (i, m) in idx.iter().enumerate() {
            assert_eq!(m.effects, 10);
            assert_abs_diff_eq!(m.mu_star, a[i].abs(), epsilon = 1e-9);
            assert_abs_diff_eq!(m.mu, a[i], epsilon = 1e-9);
            assert_abs_diff_eq!(m.sigma, 0.0, epsilon = 1e-9);
        }
    }

    #[test]
    fn morris_sees_interactions_and_skips_failed_outputs() {
        // y = x0 + 4 x1 x2 + 2 x3: genes 1 and 2 interact.
        let f = |x: &[f64]| x[0] + 4.0 * x[1] * x[2] + 2.0 * x[3];
        let morris = Morris::new(Space::real(4), 20, 4, 21).unwrap();
        let points = morris.points().to_vec();
        let mut y: Vec<f64> = points.iter().map(|p| f(&p.unit)).collect();
        let idx = morris_indices(4, &points, &y);
        assert!(idx[1].sigma > 0.3 && idx[2].sigma > 0.3, "{idx:?}");
        assert_abs_diff_eq!(idx[0].sigma, 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(idx[3].sigma, 0.0, epsilon = 1e-9);
        assert_abs_diff_eq!(idx[3].mu_star, 2.0, epsilon = 1e-9);
        // A failed evaluation removes the two effects touching it.
        y[1] = f64::NAN;
        y[7] = f64::INFINITY;
        let idx = morris_indices(4, &points, &y);
        let total: usize = idx.iter().map(|m| m.effects).sum();
        assert_eq!(total, 20 * 4 - 4);
        assert_abs_diff_eq!(idx[3].mu_star, 2.0, epsilon = 1e-9);
    }

    #[test]
    fn morris_refuses_bad_settings() {
        let cat = Space {
            continuous: vec![Continuous::Real],
            categorical: vec![2],
        };
        assert!(matches!(
            Morris::new(cat, 4, 4, 0),
            Err(OptimError::Unsupported { .. })
        ));
        assert!(matches!(
            Morris::new(Space::real(2), 4, 5, 0),
            Err(OptimError::Setting { key: "levels", .. })
        ));
        assert!(matches!(
            Morris::new(Space::real(2), 0, 4, 0),
            Err(OptimError::Setting {
                key: "trajectories",
                ..
            })
        ));
        // p = 2: Δ = 1, every gene jumps between 0 and 1.
        let m = Morris::new(Space::real(2), 3, 2, 0).unwrap();
        assert_abs_diff_eq!(m.delta(), 1.0, epsilon = 1e-15);
    }
}
