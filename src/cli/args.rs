//! The value parsers of the command line's numeric options: each refuses a value outside its
//! range with one line saying what the range is.

use robosalmon::error::limits;

/// An integer argument in `[lo, hi]`.
fn bounded(s: &str, lo: usize, hi: usize, what: &str) -> Result<usize, String> {
    let n: usize = s.trim().parse().map_err(|_| {
        format!(
            "`{}` is not a whole number; {what} must lie in [{lo}, {hi}]",
            robosalmon::error::shown(s)
        )
    })?;
    if (lo..=hi).contains(&n) {
        Ok(n)
    } else {
        Err(format!("{n}: {what} must lie in [{lo}, {hi}]"))
    }
}

/// `--budget`: a number of evaluations in `[1, MAX_BUDGET]`.
pub fn budget_arg(s: &str) -> Result<usize, String> {
    bounded(s, 1, limits::MAX_BUDGET, "the budget (evaluations)")
}

/// `--jobs`: a number of threads in `[0, MAX_JOBS]`, 0 meaning all cores.
pub fn jobs_arg(s: &str) -> Result<usize, String> {
    bounded(
        s,
        0,
        limits::MAX_JOBS,
        "the number of threads (0 = all cores)",
    )
}

/// `--repeat`: a number of repetitions in `[1, 10000]`.
pub fn repeat_arg(s: &str) -> Result<usize, String> {
    bounded(s, 1, 10_000, "the repetitions")
}

/// `--noise`: a multiplier of the default noise levels in `[0, 100]`.
pub fn noise_arg(s: &str) -> Result<f64, String> {
    let x: f64 = s.trim().parse().map_err(|_| {
        format!(
            "`{}` is not a number; the noise multiplier must lie in [0, 100]",
            robosalmon::error::shown(s)
        )
    })?;
    if (0.0..=100.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "{x}: the noise multiplier must be a finite number in [0, 100]"
        ))
    }
}
