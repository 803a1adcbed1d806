//! Pareto utilities for minimised objectives with constraint violations: dominance and
//! constraint domination (Deb et al. 2002, "A fast and elitist multiobjective genetic
//! algorithm: NSGA-II", IEEE Trans. Evol. Comput. 6(2):182–197, §VI, Definition 1), the fast
//! non-dominated sort ([`non_dominated_ranks`], §III-A), the feasible front
//! ([`pareto_front`]), the crowding distance ([`crowding_distance`], §III-B) and the 2-D
//! hypervolume ([`hypervolume_2d`]).
//!
//! NSGA-II ranks its population with these, and the study layer extracts the front of a run
//! with them. NaN objectives or violations count as +∞ (worst), negative violations as 0
//! (feasible), and an objective missing from a shorter vector counts as +∞.

/// `v`, or +∞ when it is NaN, so that a failed value ranks worst.
pub(crate) fn nan_worst(v: f64) -> f64 {
    if v.is_nan() {
        f64::INFINITY
    } else {
        v
    }
}

/// The violation `v` cleaned for comparison: NaN counts as +∞, a negative value as 0
/// (feasible).
pub(crate) fn clean_violation(v: f64) -> f64 {
    nan_worst(v).max(0.0)
}

/// Objective `k` of `f`, +∞ when missing or NaN.
fn objective(f: &[f64], k: usize) -> f64 {
    f.get(k).map_or(f64::INFINITY, |&v| nan_worst(v))
}

/// Pareto dominance for minimisation: `a` no worse in every objective and better in one.
fn pareto_dominates(a: &[f64], b: &[f64]) -> bool {
    let m = a.len().max(b.len());
    let mut better = false;
    for k in 0..m {
        let (x, y) = (objective(a, k), objective(b, k));
        if x > y {
            return false;
        }
        if x < y {
            better = true;
        }
    }
    better
}

/// Constraint domination (Deb et al. 2002, Definition 1) on cleaned violations.
fn constrained_dominates(a: &[f64], va: f64, b: &[f64], vb: f64) -> bool {
    match (va > 0.0, vb > 0.0) {
        (false, true) => true,
        (true, false) => false,
        (true, true) => va < vb,
        (false, false) => pareto_dominates(a, b),
    }
}

/// Non-domination rank of every point under constraint domination: 0 for the first front,
/// 1 for the front that only the first dominates, and so on (Deb et al. 2002, fast
/// non-dominated sort, O(M N²)).
///
/// `violation[i]` is the total constraint violation of point i (0 = feasible; a missing
/// entry counts as 0). All infeasible points rank after all feasible ones, ordered by
/// violation. NaN counts as +∞ (objective or violation).
#[must_use]
pub fn non_dominated_ranks(objectives: &[Vec<f64>], violation: &[f64]) -> Vec<usize> {
    let n = objectives.len();
    let v: Vec<f64> = (0..n)
        .map(|i| clean_violation(violation.get(i).copied().unwrap_or(0.0)))
        .collect();
    let mut dominated: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0_usize; n];
    for p in 0..n {
        for q in p + 1..n {
            if constrained_dominates(&objectives[p], v[p], &objectives[q], v[q]) {
                dominated[p].push(q);
                count[q] += 1;
            } else if constrained_dominates(&objectives[q], v[q], &objectives[p], v[p]) {
                dominated[q].push(p);
                count[p] += 1;
            }
        }
    }
    let mut rank = vec![0_usize; n];
    let mut front: Vec<usize> = (0..n).filter(|&i| count[i] == 0).collect();
    let mut r = 0;
    while !front.is_empty() {
        let mut next = Vec::new();
        for &p in &front {
            rank[p] = r;
            for &q in &dominated[p] {
                count[q] -= 1;
                if count[q] == 0 {
                    next.push(q);
                }
            }
        }
        front = next;
        r += 1;
    }
    rank
}

/// Indices, in input order, of the feasible points that no other feasible point Pareto
/// dominates (minimisation). Duplicates of a non-dominated point are **all kept** (equal
/// points do not dominate each other). A missing `violation` entry counts as feasible; NaN
/// objectives count as +∞.
#[must_use]
pub fn pareto_front(objectives: &[Vec<f64>], violation: &[f64]) -> Vec<usize> {
    let feasible: Vec<usize> = (0..objectives.len())
        .filter(|&i| clean_violation(violation.get(i).copied().unwrap_or(0.0)) <= 0.0)
        .collect();
    feasible
        .iter()
        .copied()
        .filter(|&i| {
            !feasible
                .iter()
                .any(|&j| j != i && pareto_dominates(&objectives[j], &objectives[i]))
        })
        .collect()
}

/// Crowding distance of each member of one front (Deb et al. 2002, §III-B): for each
/// objective, sort the front and add to every interior member the gap between its two
/// neighbours divided by the objective's range; the two boundary members of each objective
/// get +∞. An objective with zero or non-finite range, and gaps that are not finite, add
/// nothing to interior members. Ties are broken by input order, so the result is
/// deterministic. Missing or NaN objectives count as +∞.
#[must_use]
pub fn crowding_distance(objectives: &[Vec<f64>]) -> Vec<f64> {
    let n = objectives.len();
    let mut distance = vec![0.0; n];
    if n <= 2 {
        return vec![f64::INFINITY; n];
    }
    let m = objectives.iter().map(Vec::len).max().unwrap_or(0);
    let mut order: Vec<usize> = (0..n).collect();
    for k in 0..m {
        let f = |i: usize| objective(&objectives[i], k);
        order.sort_by(|&a, &b| f(a).total_cmp(&f(b)).then(a.cmp(&b)));
        distance[order[0]] = f64::INFINITY;
        distance[order[n - 1]] = f64::INFINITY;
        let range = f(order[n - 1]) - f(order[0]);
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        for w in order.windows(3) {
            let gap = (f(w[2]) - f(w[0])) / range;
            if gap.is_finite() {
                distance[w[1]] += gap;
            }
        }
    }
    distance
}

/// Area dominated by a two-objective front and bounded by `reference`, both objectives
/// minimised (the 2-D hypervolume indicator of Zitzler & Thiele 1998), by a sweep in the
/// first objective. Points not strictly better than the reference in both objectives, or
/// with non-finite values, add nothing; dominated points and duplicates are harmless.
#[must_use]
pub fn hypervolume_2d(front: &[[f64; 2]], reference: [f64; 2]) -> f64 {
    if !(reference[0].is_finite() && reference[1].is_finite()) {
        return 0.0;
    }
    let mut pts: Vec<[f64; 2]> = front
        .iter()
        .copied()
        .filter(|p| {
            p[0].is_finite() && p[1].is_finite() && p[0] < reference[0] && p[1] < reference[1]
        })
        .collect();
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    let mut area = 0.0;
    let mut height = reference[1];
    for p in pts {
        if p[1] < height {
            area += (reference[0] - p[0]) * (height - p[1]);
            height = p[1];
        }
    }
    area
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn ranks_follow_constraint_domination() {
        let f = vec![
            vec![1.0, 1.0],      // 0: feasible, front 0
            vec![2.0, 2.0],      // 1: feasible, dominated by 0
            vec![0.0, 3.0],      // 2: feasible, front 0
            vec![0.0, 0.0],      // 3: infeasible (0.5)
            vec![0.0, 0.0],      // 4: infeasible (0.2)
            vec![3.0, 3.0],      // 5: feasible, dominated by 1
            vec![1.0, 1.0],      // 6: duplicate of 0
            vec![f64::NAN, 0.5], // 7: NaN objective → +∞, not dominated by 0
        ];
        let v = [0.0, 0.0, 0.0, 0.5, 0.2, 0.0, 0.0, 0.0];
        assert_eq!(non_dominated_ranks(&f, &v), vec![0, 1, 0, 4, 3, 2, 0, 0]);
        assert_eq!(pareto_front(&f, &v), vec![0, 2, 6, 7]);
        // Missing violations count as feasible; NaN violation as the worst.
        assert_eq!(non_dominated_ranks(&f[..2], &[f64::NAN]), vec![1, 0]);
        assert!(non_dominated_ranks(&[], &[]).is_empty());
    }

    #[test]
    fn crowding_distance_matches_a_hand_computation() {
        let f = vec![
            vec![0.0, 4.0],
            vec![1.0, 3.0],
            vec![3.0, 1.0],
            vec![4.0, 0.0],
        ];
        let d = crowding_distance(&f);
        assert!(d[0].is_infinite() && d[3].is_infinite());
        // Point 1: (3 − 0)/4 + (4 − 1)/4 = 1.5; point 2: (4 − 1)/4 + (3 − 0)/4 = 1.5.
        assert_abs_diff_eq!(d[1], 1.5, epsilon = 1e-12);
        assert_abs_diff_eq!(d[2], 1.5, epsilon = 1e-12);
        let d = crowding_distance(&[
            vec![0.0, 1.0],
            vec![0.5, 0.5],
            vec![0.6, 0.4],
            vec![1.0, 0.0],
        ]);
        assert_abs_diff_eq!(d[1], 1.2, epsilon = 1e-12);
        assert_abs_diff_eq!(d[2], 1.0, epsilon = 1e-12);
        assert_eq!(crowding_distance(&[vec![1.0]]), vec![f64::INFINITY]);
        // Constant objective and infinite values add nothing, and never NaN.
        let d = crowding_distance(&[vec![1.0, 0.0], vec![1.0, f64::INFINITY], vec![1.0, 2.0]]);
        assert!(d.iter().all(|x| !x.is_nan()));
    }

    #[test]
    fn hypervolume_2d_matches_hand_computations() {
        let front = [[1.0, 3.0], [2.0, 2.0], [3.0, 1.0]];
        assert_abs_diff_eq!(hypervolume_2d(&front, [4.0, 4.0]), 6.0, epsilon = 1e-12);
        // Order, dominated points, duplicates and points beyond the reference change nothing.
        let messy = [
            [3.0, 1.0],
            [2.5, 2.5],
            [1.0, 3.0],
            [2.0, 2.0],
            [2.0, 2.0],
            [5.0, 0.0],
            [f64::NAN, 0.0],
        ];
        assert_abs_diff_eq!(hypervolume_2d(&messy, [4.0, 4.0]), 6.0, epsilon = 1e-12);
        assert_abs_diff_eq!(hypervolume_2d(&[], [1.0, 1.0]), 0.0, epsilon = 0.0);
        // A sampled ZDT1 front approaches the analytic value 0.8767 from below.
        let n = 2000;
        let pts: Vec<[f64; 2]> = (0..=n)
            .map(|i| {
                let f1 = f64::from(i) / f64::from(n);
                [f1, 1.0 - f1.sqrt()]
            })
            .collect();
        let hv = hypervolume_2d(&pts, [1.1, 1.1]);
        assert_abs_diff_eq!(hv, 0.1 + 2.0 / 3.0 + 0.11, epsilon = 1e-3);
        assert!(hv < 0.1 + 2.0 / 3.0 + 0.11);
    }
}
