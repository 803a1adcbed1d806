//! Signal helpers for manoeuvre metrics: moving averages over a tail-beat period, threshold
//! crossings with linear interpolation, and the algebraic (Kåsa) circle fit.

/// Centred moving average over exactly `window` sample intervals (trapezoidal weights: the two
/// end samples count half), so a signal periodic in `window` samples averages to its mean
/// exactly. Near the ends, where the window does not fit, the plain mean of what is there.
#[must_use]
pub fn centred_mean(x: &[f64], window: usize) -> Vec<f64> {
    let n = x.len();
    if window <= 1 || n == 0 {
        return x.to_vec();
    }
    let half = window / 2;
    let mut prefix = Vec::with_capacity(n + 1);
    prefix.push(0.0);
    for v in x {
        prefix.push(prefix.last().copied().unwrap_or(0.0) + v);
    }
    (0..n)
        .map(|i| {
            if i >= half && i + half < n {
                let (a, b) = (i - half, i + half);
                let inner = prefix[b + 1] - prefix[a] - 0.5 * (x[a] + x[b]);
                inner / (2 * half) as f64
            } else {
                let a = i.saturating_sub(half);
                let b = (i + half + 1).min(n);
                (prefix[b] - prefix[a]) / (b - a) as f64
            }
        })
        .collect()
}

/// Mean of `x` over the half-open index range.
#[must_use]
pub fn mean(x: &[f64]) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    x.iter().sum::<f64>() / x.len() as f64
}

/// First time at or after index `from` where `x` crosses `level` upward (`rising`) or
/// downward, interpolated linearly between samples.
#[must_use]
pub fn first_crossing(t: &[f64], x: &[f64], level: f64, from: usize, rising: bool) -> Option<f64> {
    for i in from.max(1)..x.len() {
        let (a, b) = (x[i - 1] - level, x[i] - level);
        let crossed = if rising {
            a < 0.0 && b >= 0.0
        } else {
            a > 0.0 && b <= 0.0
        };
        if crossed {
            let f = a / (a - b);
            return Some(t[i - 1] + f * (t[i] - t[i - 1]));
        }
    }
    None
}

/// Linear interpolation of the series (t, x) at time `at` (clamped to the ends).
#[must_use]
pub fn sample_at(t: &[f64], x: &[f64], at: f64) -> f64 {
    let n = t.len();
    if at <= t[0] {
        return x[0];
    }
    if at >= t[n - 1] {
        return x[n - 1];
    }
    let i = t.partition_point(|&v| v <= at).clamp(1, n - 1);
    let f = (at - t[i - 1]) / (t[i] - t[i - 1]);
    x[i - 1] + f * (x[i] - x[i - 1])
}

/// Algebraic least-squares circle fit (Kåsa 1976): minimises Σ(x² + y² + D x + E y + F)².
/// Returns (centre x, centre y, radius), or `None` for degenerate (collinear) points.
#[must_use]
pub fn kasa_circle_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    // Centre the data for conditioning.
    let (mx, my) = (mean(x), mean(y));
    let mut a = nalgebra::Matrix3::<f64>::zeros();
    let mut b = nalgebra::Vector3::<f64>::zeros();
    for i in 0..n {
        let (u, v) = (x[i] - mx, y[i] - my);
        let row = nalgebra::Vector3::new(u, v, 1.0);
        let rhs = -(u * u + v * v);
        a += row * row.transpose();
        b += row * rhs;
    }
    let s = a.lu().solve(&b)?;
    let (cx, cy) = (-0.5 * s[0], -0.5 * s[1]);
    let r2 = cx * cx + cy * cy - s[2];
    (r2 > 0.0).then(|| (cx + mx, cy + my, r2.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn circle_fit_recovers_a_known_circle() {
        let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.031).collect();
        let x: Vec<f64> = t.iter().map(|a| 1.5 + 2.0 * a.cos()).collect();
        let y: Vec<f64> = t.iter().map(|a| -0.7 + 2.0 * a.sin()).collect();
        let (cx, cy, r) = kasa_circle_fit(&x, &y).unwrap();
        // Exact data: round-off only.
        assert_relative_eq!(cx, 1.5, epsilon = 1e-9);
        assert_relative_eq!(cy, -0.7, epsilon = 1e-9);
        assert_relative_eq!(r, 2.0, epsilon = 1e-9);
    }

    #[test]
    fn crossing_is_interpolated() {
        let t = [0.0, 1.0, 2.0];
        let x = [0.0, 1.0, 3.0];
        assert_relative_eq!(
            first_crossing(&t, &x, 2.0, 0, true).unwrap(),
            1.5,
            epsilon = 1e-15
        );
        assert!(first_crossing(&t, &x, 5.0, 0, true).is_none());
    }

    #[test]
    fn centred_mean_removes_a_whole_period_oscillation() {
        // 20 samples per period and a 20-interval trapezoidal window: exact up to round-off.
        let x: Vec<f64> = (0..400)
            .map(|i| 2.0 + (2.0 * std::f64::consts::PI * i as f64 / 20.0).sin())
            .collect();
        let m = centred_mean(&x, 20);
        for v in &m[20..380] {
            assert_relative_eq!(*v, 2.0, epsilon = 1e-12);
        }
    }
}
