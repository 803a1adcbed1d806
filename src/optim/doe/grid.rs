//! The full-factorial design: the [`Grid`] sampler and its size limit.

use super::{check_levels, Batches, Design};
use crate::optim::types::{Continuous, OptimError, Point, Space};

/// Largest full-factorial grid [`Grid::new`] accepts.
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// Full-factorial grid sampler in lexicographic order: genes are ordered continuous first
/// then categorical, and the last gene varies fastest.
///
/// Real genes take `points_per_axis` evenly spaced values including 0 and 1 (a single point
/// per axis is 0.5), integer genes every level centre (j + ½)/k, categorical genes every
/// level.
#[derive(Debug, Clone)]
pub struct Grid {
    axes: Vec<Vec<f64>>,
    categorical: Vec<usize>,
    batches: Batches,
}

impl Grid {
    /// The grid of `space` with `points_per_axis` values per real gene.
    ///
    /// # Errors
    /// [`OptimError::Setting`] (`points_per_axis`) when it is 0 with a real gene, or the grid
    /// would exceed [`MAX_GRID_POINTS`] points; [`OptimError::Unsupported`] for a gene with
    /// 0 levels.
    pub fn new(space: Space, points_per_axis: usize) -> Result<Self, OptimError> {
        check_levels("grid", &space)?;
        let has_real = space
            .continuous
            .iter()
            .any(|c| matches!(c, Continuous::Real));
        if has_real && points_per_axis == 0 {
            return Err(OptimError::Setting {
                key: "points_per_axis",
                value: "0".into(),
                reason: "at least 1 point per axis".into(),
            });
        }
        let sizes = space.continuous.iter().map(|c| match *c {
            Continuous::Real => points_per_axis,
            Continuous::Integer(k) => k,
        });
        let mut total: usize = 1;
        for size in sizes.chain(space.categorical.iter().copied()) {
            total = match total.checked_mul(size) {
                Some(t) if t <= MAX_GRID_POINTS => t,
                _ => {
                    return Err(OptimError::Setting {
                        key: "points_per_axis",
                        value: points_per_axis.to_string(),
                        reason: format!("the grid would exceed {MAX_GRID_POINTS} points"),
                    })
                }
            };
        }
        let axes: Vec<Vec<f64>> = space
            .continuous
            .iter()
            .map(|c| match *c {
                Continuous::Real if points_per_axis == 1 => vec![0.5],
                #[allow(clippy::cast_precision_loss)]
                Continuous::Real => (0..points_per_axis)
                    .map(|j| j as f64 / (points_per_axis - 1) as f64)
                    .collect(),
                #[allow(clippy::cast_precision_loss)]
                Continuous::Integer(k) => (0..k).map(|j| (j as f64 + 0.5) / k as f64).collect(),
            })
            .collect();
        Ok(Self {
            axes,
            categorical: space.categorical,
            batches: Batches::new(total),
        })
    }

    /// Number of grid points.
    #[must_use]
    pub fn len(&self) -> usize {
        self.batches.total
    }

    /// Whether the grid has no point (never: `new` refuses empty axes; kept for the `len`
    /// convention).
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.batches.total == 0
    }

    /// Grid point number `index` (0-based, lexicographic, last gene fastest).
    #[must_use]
    pub fn point(&self, index: usize) -> Point {
        let mut rest = index;
        let mut level = vec![0; self.categorical.len()];
        for (l, &k) in level.iter_mut().zip(&self.categorical).rev() {
            *l = rest % k;
            rest /= k;
        }
        let mut unit = vec![0.0; self.axes.len()];
        for (u, axis) in unit.iter_mut().zip(&self.axes).rev() {
            *u = axis[rest % axis.len()];
            rest /= axis.len();
        }
        Point { unit, level }
    }
}

impl Design for Grid {
    const NAME: &'static str = "grid";

    fn batches(&mut self) -> &mut Batches {
        &mut self.batches
    }

    fn make(&mut self, start: usize, count: usize) -> Vec<Point> {
        (start..start + count).map(|i| self.point(i)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::tests::drain;
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn grid_counts_and_orders_lexicographically() {
        let space = Space {
            continuous: vec![Continuous::Real, Continuous::Integer(2)],
            categorical: vec![3],
        };
        let mut grid = Grid::new(space, 3).unwrap();
        assert_eq!(grid.len(), 3 * 2 * 3);
        let points = drain(&mut grid);
        assert_eq!(points.len(), 18);
        let expect = |i: usize| {
            let reals = [0.0, 0.5, 1.0];
            let ints = [0.25, 0.75];
            (reals[i / 6], ints[(i / 3) % 2], i % 3)
        };
        for (i, p) in points.iter().enumerate() {
            let (a, b, c) = expect(i);
            assert_abs_diff_eq!(p.unit[0], a, epsilon = 1e-15);
            assert_abs_diff_eq!(p.unit[1], b, epsilon = 1e-15);
            assert_eq!(p.level, vec![c]);
        }
        let single = drain(&mut Grid::new(Space::real(2), 1).unwrap());
        assert_eq!(single, vec![Point::continuous(vec![0.5, 0.5])]);
        // 100 batches of 64 would be needed past the limit: refused up front.
        assert!(Grid::new(Space::real(6), 10).is_ok()); // 10^6 exactly
        assert!(matches!(
            Grid::new(Space::real(7), 10),
            Err(OptimError::Setting {
                key: "points_per_axis",
                ..
            })
        ));
        assert!(Grid::new(Space::real(1), 0).is_err());
        // A huge product must not overflow.
        assert!(Grid::new(Space::real(40), usize::MAX / 2).is_err());
    }
}
