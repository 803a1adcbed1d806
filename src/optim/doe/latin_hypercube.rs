//! The Latin-hypercube design (McKay, Beckman & Conover 1979): the [`LatinHypercube`] sampler
//! and the construction it shares with the population methods, which start from such a design.

use rand::Rng;

use super::{check_levels, permutation, shuffle, Batches, Design};
use crate::optim::types::{rng_from, Continuous, OptimError, Point, Space, StudyRng};

const STREAM_LHS: u64 = 0x4c48_5331;

/// `n` levels of a `k`-level gene, each level ⌊n/k⌋ or ⌈n/k⌉ times (which levels get the
/// extra copy is random), in random order.
fn balanced_levels(n: usize, k: usize, rng: &mut StudyRng) -> Vec<usize> {
    let k = k.max(1);
    let mut v = Vec::with_capacity(n);
    for _ in 0..n / k {
        v.extend(0..k);
    }
    let extra = permutation(k, rng);
    v.extend_from_slice(&extra[..n % k]);
    shuffle(&mut v, rng);
    v
}

/// The initial population of a population method: a Latin hypercube of `n` points whose
/// first entries are replaced by the given starting points (the baseline design).
pub(crate) fn initial_population(
    space: &Space,
    n: usize,
    initial: &[Point],
    rng: &mut StudyRng,
) -> Vec<Point> {
    let mut pts = latin_hypercube_points(space, n, false, rng);
    for (slot, p) in pts.iter_mut().zip(initial) {
        slot.clone_from(p);
    }
    pts
}

/// `samples` points of a Latin hypercube (McKay, Beckman & Conover 1979) of `space`.
///
/// Each real gene is cut into `samples` equal bins and every bin holds exactly one point:
/// at a uniformly random position in the bin, or at its centre when `centred`. The bins are
/// matched to points by an independent random permutation per gene. Integer and categorical
/// genes take their levels as evenly as possible (each level ⌊n/k⌋ or ⌈n/k⌉ times) in random
/// order; an integer gene's unit value is the level centre (j + ½)/k. A level count of 0 is
/// treated as 1.
///
/// Shared with the population-based methods, which start from such a design.
#[must_use]
pub fn latin_hypercube_points(
    space: &Space,
    samples: usize,
    centred: bool,
    rng: &mut StudyRng,
) -> Vec<Point> {
    let n = samples;
    let mut points = vec![
        Point {
            unit: vec![0.5; space.n_continuous()],
            level: vec![0; space.categorical.len()],
        };
        n
    ];
    #[allow(clippy::cast_precision_loss)]
    let nf = n as f64;
    for (g, gene) in space.continuous.iter().enumerate() {
        match *gene {
            Continuous::Real => {
                let bins = permutation(n, rng);
                for (p, &bin) in points.iter_mut().zip(&bins) {
                    let offset = if centred { 0.5 } else { rng.random::<f64>() };
                    #[allow(clippy::cast_precision_loss)]
                    let u = (bin as f64 + offset) / nf;
                    p.unit[g] = u.clamp(0.0, 1.0);
                }
            }
            Continuous::Integer(k) => {
                let k = k.max(1);
                let levels = balanced_levels(n, k, rng);
                for (p, &j) in points.iter_mut().zip(&levels) {
                    #[allow(clippy::cast_precision_loss)]
                    let u = (j as f64 + 0.5) / k as f64;
                    p.unit[g] = u;
                }
            }
        }
    }
    for (g, &k) in space.categorical.iter().enumerate() {
        let levels = balanced_levels(n, k, rng);
        for (p, &j) in points.iter_mut().zip(&levels) {
            p.level[g] = j;
        }
    }
    points
}

/// Latin-hypercube sampler (McKay, Beckman & Conover 1979); see [`latin_hypercube_points`]
/// for the construction.
#[derive(Debug, Clone)]
pub struct LatinHypercube {
    space: Space,
    samples: usize,
    seed: u64,
    centred: bool,
    points: Option<Vec<Point>>,
    batches: Batches,
}

impl LatinHypercube {
    /// A design of `samples` points of `space`, drawn from `seed`.
    ///
    /// # Errors
    /// [`OptimError::Unsupported`] for a categorical or integer gene with 0 levels.
    pub fn new(space: Space, samples: usize, seed: u64) -> Result<Self, OptimError> {
        check_levels("latin-hypercube", &space)?;
        Ok(Self {
            space,
            samples,
            seed,
            centred: false,
            points: None,
            batches: Batches::new(samples),
        })
    }

    /// Put each real gene's value at the centre of its bin instead of at a random position
    /// in it ("centred" or "midpoint" Latin hypercube). Effective before the first `ask`.
    #[must_use]
    pub fn centred(mut self, centred: bool) -> Self {
        if self.points.is_none() {
            self.centred = centred;
        }
        self
    }

    /// The whole design, in the order it is asked.
    #[must_use]
    pub fn points(&mut self) -> &[Point] {
        let (space, samples, centred, seed) = (&self.space, self.samples, self.centred, self.seed);
        self.points.get_or_insert_with(|| {
            let mut rng = rng_from(seed, STREAM_LHS);
            latin_hypercube_points(space, samples, centred, &mut rng)
        })
    }
}

impl Design for LatinHypercube {
    const NAME: &'static str = "latin-hypercube";

    fn batches(&mut self) -> &mut Batches {
        &mut self.batches
    }

    fn make(&mut self, start: usize, count: usize) -> Vec<Point> {
        self.points()[start..start + count].to_vec()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::drain;
    use super::*;
    use approx::assert_abs_diff_eq;

    fn mixed_space() -> Space {
        Space {
            continuous: vec![Continuous::Real, Continuous::Integer(4), Continuous::Real],
            categorical: vec![3, 1],
        }
    }

    #[test]
    fn lhs_stratifies_every_real_gene_and_balances_levels() {
        let n = 100;
        let mut lhs = LatinHypercube::new(mixed_space(), n, 7).unwrap();
        let points = drain(&mut lhs);
        assert_eq!(points.len(), n);
        for g in [0, 2] {
            let mut bins: Vec<usize> = points
                .iter()
                .map(|p| {
                    assert!((0.0..=1.0).contains(&p.unit[g]));
                    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
                    let b = (p.unit[g] * n as f64).floor() as usize;
                    b
                })
                .collect();
            bins.sort_unstable();
            assert_eq!(
                bins,
                (0..n).collect::<Vec<_>>(),
                "gene {g}: one point per bin"
            );
        }
        // Integer gene with 4 levels: 25 of each level centre.
        for j in 0..4 {
            #[allow(clippy::cast_precision_loss)]
            let centre = (j as f64 + 0.5) / 4.0;
            let count = points
                .iter()
                .filter(|p| (p.unit[1] - centre).abs() < 1e-12)
                .count();
            assert_eq!(count, 25);
        }
        // 100 samples over 3 levels: 33 or 34 each.
        for j in 0..3 {
            let count = points.iter().filter(|p| p.level[0] == j).count();
            assert!(count == 33 || count == 34, "level {j}: {count}");
        }
        assert!(points.iter().all(|p| p.level[1] == 0));
    }

    #[test]
    fn lhs_centred_uses_bin_centres_and_seed_matters() {
        let n = 10;
        let mut lhs = LatinHypercube::new(Space::real(3), n, 1)
            .unwrap()
            .centred(true);
        let points = drain(&mut lhs);
        for g in 0..3 {
            let mut v: Vec<f64> = points.iter().map(|p| p.unit[g]).collect();
            v.sort_by(f64::total_cmp);
            for (k, x) in v.iter().enumerate() {
                #[allow(clippy::cast_precision_loss)]
                let centre = (k as f64 + 0.5) / n as f64;
                assert_abs_diff_eq!(*x, centre, epsilon = 1e-12);
            }
        }
        let a = drain(&mut LatinHypercube::new(Space::real(3), 50, 5).unwrap());
        let b = drain(&mut LatinHypercube::new(Space::real(3), 50, 5).unwrap());
        let c = drain(&mut LatinHypercube::new(Space::real(3), 50, 6).unwrap());
        assert_eq!(a, b);
        assert_ne!(a, c);
    }
}
