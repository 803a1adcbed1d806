//! The multi-start fit driver: the starts (initial design plus a seeded Latin hypercube)
//! through the studies' evaluator, Levenberg–Marquardt on the best of them, the step check
//! (and refinement), then the uncertainty, the goodness of fit, the resampling interval, the
//! identifiability warnings, the profiles, the headline intervals and the linear first
//! estimate.

use super::goodness::Goodness;
use super::linear;
use super::lm::{cost, levenberg_marquardt, LmResult};
use super::resample::{resample, Method, Resampling};
use super::spec::Identification;
use super::steps::{check_and_refine, StepCheck, SHIFT_LIMIT_SE};
use super::uncertainty::{identifiability_warnings, profile, uncertainty, Profile, Uncertainty};

/// The cost of a start, as an evaluator problem on the unit box of the parameters: the
/// multi-start's evaluations, which an MPI job's worker ranks evaluate too.
pub struct StartCost<'a> {
    id: &'a Identification,
    lo: Vec<f64>,
    spans: Vec<f64>,
    names: Vec<String>,
}

impl<'a> StartCost<'a> {
    /// The start problem of `id`.
    #[must_use]
    pub fn new(id: &'a Identification) -> Self {
        let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
        let spans = id
            .file
            .parameters
            .iter()
            .zip(&lo)
            .map(|(q, l)| q.upper - l)
            .collect();
        Self {
            id,
            lo,
            spans,
            names: vec!["cost".into()],
        }
    }

    fn theta(&self, p: &crate::optim::Point) -> Vec<f64> {
        p.unit
            .iter()
            .zip(&self.lo)
            .zip(&self.spans)
            .map(|((u, l), s)| l + u * s)
            .collect()
    }
}

impl crate::eval::Problem for StartCost<'_> {
    fn metric_names(&self) -> &[String] {
        &self.names
    }
    fn key(&self, p: &crate::optim::Point) -> crate::eval::DesignKey {
        crate::eval::DesignKey(self.theta(p).iter().map(|x| x.to_bits()).collect())
    }
    fn evaluate(
        &self,
        p: &crate::optim::Point,
        _deadline: Option<crate::sim::Deadline>,
    ) -> Result<Vec<f64>, crate::eval::EvalFailure> {
        self.id
            .residuals(&self.theta(p))
            .map(|r| vec![cost(&r)])
            .map_err(crate::eval::EvalFailure::from)
    }
}

/// A finished fit.
#[derive(Debug, Clone)]
pub struct FitResult {
    /// The lowest-cost Levenberg–Marquardt run over the refined starts.
    pub best: LmResult,
    /// Covariance, standard errors, 95 % intervals and correlations of the best fit.
    pub uncertainty: Uncertainty,
    /// Warnings about identifiability and goodness of fit ([`super::goodness`]).
    pub warnings: Vec<String>,
    /// Cost of each start (initial first), before refinement.
    pub start_costs: Vec<f64>,
    /// Profile-likelihood curves of the parameters the study asked to profile (empty if none).
    pub profiles: Vec<Profile>,
    /// Residual evaluations in all: the starts, their refinement and any profiles.
    pub evaluations: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// The linear first estimate of the surge coefficients (tendon forward runs only), or why
    /// there is none.
    pub first_estimate: Result<linear::SurgeEstimate, String>,
    /// Goodness of fit against the stated noise, with its misfit verdict.
    pub goodness: Goodness,
    /// The run-level resampling interval, or `None` when the study asks for none or the data
    /// have a single unit.
    pub resampling: Option<Resampling>,
    /// The step check at half the simulation steps (and any refinement).
    pub step_check: StepCheck,
    /// The simulation steps (fast, vehicle; s) of the estimate when the refinement changed
    /// them, else `None` (the vehicle file's).
    pub steps: Option<(f64, f64)>,
    /// The headline 95 % interval of each parameter ([`headline`]).
    pub headline: Vec<Headline>,
}

/// The interval a fit reports first for one parameter, and which one it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Headline {
    /// The 95 % interval, low end first, clipped to the parameter's bounds.
    pub ci95: [f64; 2],
    /// Which interval it is: `linearised`, `profile` or the resampling method.
    pub kind: String,
}

/// The headline interval of parameter `k`: the widest credible one. Without misfit that is
/// the wider of the linearised and the profile interval (when profiled with both ends
/// found); with misfit the resampling interval also competes, since only it includes the
/// model error. The widest is clipped to the bounds `(lower, upper)`, which a fit never
/// leaves.
#[must_use]
pub fn headline(
    k: usize,
    best: &LmResult,
    linear_half: f64,
    profile: Option<[f64; 2]>,
    resampling: Option<(&str, [f64; 2])>,
    misfit: bool,
    (lower, upper): (f64, f64),
) -> Headline {
    let th = best.theta[k];
    let mut out = (
        [th - linear_half, th + linear_half],
        "linearised".to_string(),
    );
    let wider = |a: [f64; 2], b: &[f64; 2]| {
        a.iter().all(|x| x.is_finite()) && (a[1] - a[0] > b[1] - b[0] || b[1].is_nan())
    };
    if let Some(p) = profile {
        if wider(p, &out.0) {
            out = (p, "profile".into());
        }
    }
    if misfit {
        if let Some((kind, r)) = resampling {
            if wider(r, &out.0) {
                out = (r, kind.to_string());
            }
        }
    }
    Headline {
        ci95: [out.0[0].max(lower), out.0[1].min(upper)],
        kind: out.1,
    }
}

/// How a resampling interval is named as a headline: `jackknife over 5 runs`.
#[must_use]
pub fn resampling_kind(method: Method, units: &str) -> String {
    match method {
        Method::Jackknife => format!("jackknife over {units}"),
        Method::Bootstrap => format!("bootstrap over {units}"),
        Method::None => "none".into(),
    }
}

/// Runs the identification.
///
/// # Errors
/// Every start fails.
pub fn fit(id: &Identification) -> Result<FitResult, String> {
    fit_with(id, None)
}

/// As [`fit`], with the multi-start's evaluations on `farm` (an MPI job's worker ranks); the
/// Levenberg–Marquardt refinements, the covariance and the profiles run here.
///
/// # Errors
/// Every start fails.
pub fn fit_with(
    id: &Identification,
    farm: Option<&dyn crate::eval::Farm>,
) -> Result<FitResult, String> {
    let t0 = std::time::Instant::now();
    let p = id.n_params();
    let lo: Vec<f64> = id.file.parameters.iter().map(|q| q.lower).collect();
    let hi: Vec<f64> = id.file.parameters.iter().map(|q| q.upper).collect();
    let spans: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| b - a).collect();
    let mut rng = crate::optim::rng_from(id.file.seed, 0x4944);
    let lhs = crate::optim::doe::latin_hypercube_points(
        &crate::optim::Space::real(p),
        id.file.starts,
        false,
        &mut rng,
    );
    let mut starts = vec![id.initial.clone()];
    starts.extend(lhs.iter().map(|pt| {
        pt.unit
            .iter()
            .zip(&lo)
            .zip(&spans)
            .map(|((u, l), s)| l + u * s)
            .collect()
    }));
    let f = |th: &[f64]| id.residuals(th);
    // The starts go through the studies' evaluator (parallel, cached, deterministic).
    let problem = StartCost::new(id);
    let scoring = crate::eval::Scoring {
        objectives: vec![crate::eval::Objective {
            target: None,
            metric: "cost".into(),
            index: 0,
            sign: 1.0,
            weight: 1.0,
            scale: 1.0,
        }],
        constraints: Vec::new(),
        policy: crate::eval::FailurePolicies::default(),
        failure_penalty: 0.0,
        constraint_penalty: 0.0,
        multi_objective: false,
    };
    let mut ev = crate::eval::Evaluator::new(&problem, scoring, 0)
        .map_err(|e| e.to_string())?
        .with_farm(farm);
    let points: Vec<crate::optim::Point> = starts
        .iter()
        .map(|th| {
            crate::optim::Point::continuous(
                th.iter()
                    .zip(&lo)
                    .zip(&spans)
                    .map(|((x, l), s)| (x - l) / s)
                    .collect(),
            )
        })
        .collect();
    let start_costs: Vec<f64> = ev
        .evaluate(points, &|_| {})
        .map_err(|e| e.to_string())?
        .iter()
        .map(|o| o.penalised)
        .collect();
    let mut order: Vec<usize> = (0..starts.len()).collect();
    order.sort_by(|&a, &b| start_costs[a].total_cmp(&start_costs[b]).then(a.cmp(&b)));
    let fixed = vec![false; p];
    let fits: Vec<Result<LmResult, String>> = order
        .iter()
        .take(id.file.refine.max(1))
        .filter(|&&i| start_costs[i].is_finite())
        .map(|&i| levenberg_marquardt(&f, &starts[i], &lo, &hi, &fixed, id.file.max_iterations))
        .collect();
    let mut evaluations = starts.len();
    let mut best: Option<LmResult> = None;
    for r in fits.into_iter().flatten() {
        evaluations += r.evaluations;
        if best.as_ref().is_none_or(|b| r.cost < b.cost) {
            best = Some(r);
        }
    }
    let best = best.ok_or("every start failed to simulate")?;
    // The steps: checked at half, and refined when the study asks.
    let (work, best, step_check, n) = check_and_refine(id, best, &spans)?;
    evaluations += n;
    let id = &work;
    let f = |th: &[f64]| id.residuals(th);
    let unc = uncertainty(&best, &spans);
    let mut warnings = identifiability_warnings(&id.file.parameters, &best, &unc, &spans);
    let blocks = id.residual_blocks(&best.theta)?;
    let goodness = Goodness::new(unc.s2, unc.dof, &blocks);
    warnings.extend(super::goodness::warnings(&goodness));
    if !step_check.error.is_empty() {
        warnings.push(format!(
            "the step check at half the simulation steps could not be made: {}",
            step_check.error
        ));
    } else if !step_check.converged {
        let (df, dv) = step_check.steps();
        let level = step_check
            .levels
            .last()
            .map_or(f64::NAN, |l| l.max_shift_se());
        warnings.push(format!(
            "not step-converged: at half the simulation steps ({} / {} ms) the estimate would move by up to {level:.2} standard errors (limit {SHIFT_LIMIT_SE}); refit with refine_steps = true or smaller sim.dt_fast_s and sim.dt_vehicle_s",
            0.5e3 * df,
            0.5e3 * dv
        ));
    }
    let resampling = resample(id, &best, &id.file.resampling)?;
    if let Some(r) = &resampling {
        evaluations += r.evaluations;
    }
    if goodness.misfit && resampling.is_none() {
        warnings.push(if id.file.resampling.method == Method::None {
            "misfit, but the study asks for no resampling interval: the headline intervals are the linearised ones and understate the uncertainty".to_string()
        } else {
            "misfit, but the data have a single resampling unit: the headline intervals are the linearised ones and understate the uncertainty".to_string()
        });
    }
    let mut profiles = Vec::new();
    for key in &id.file.profile {
        let k = id
            .file
            .parameters
            .iter()
            .position(|q| &q.key == key)
            .unwrap_or(0);
        let bounds = (lo.as_slice(), hi.as_slice());
        profiles.push(profile(
            &f,
            key,
            k,
            &best,
            &unc,
            bounds,
            id.file.max_iterations,
        ));
        evaluations += 9 * 10;
    }
    let first_estimate = match id.baseline.kind() {
        crate::config::VehicleKind::Tendon => {
            linear::surge_first_estimate(&id.runs, id.baseline_surge_mass_kg())
        }
        crate::config::VehicleKind::Propeller | crate::config::VehicleKind::Auv => {
            Err("the first estimate needs tail-frequency runs (tendon vehicle)".into())
        }
    };
    let kind = resampling
        .as_ref()
        .map(|r| resampling_kind(r.method, &r.units));
    let headline = (0..p)
        .map(|k| {
            let key = &id.file.parameters[k].key;
            headline(
                k,
                &best,
                unc.ci95[k],
                profiles
                    .iter()
                    .find(|q| &q.key == key)
                    .map(|q| [q.low, q.high]),
                resampling
                    .as_ref()
                    .zip(kind.as_deref())
                    .map(|(r, kind)| (kind, r.ci95[k])),
                goodness.misfit,
                (lo[k], hi[k]),
            )
        })
        .collect();
    Ok(FitResult {
        goodness,
        resampling,
        steps: id.steps,
        step_check,
        headline,
        first_estimate,
        best,
        uncertainty: unc,
        warnings,
        start_costs,
        profiles,
        evaluations,
        wall_s: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(theta: f64) -> LmResult {
        LmResult {
            theta: vec![theta],
            cost: 0.0,
            iterations: 0,
            evaluations: 0,
            residuals: Vec::new(),
            jacobian: nalgebra::DMatrix::zeros(0, 1),
        }
    }

    #[test]
    fn the_headline_is_the_widest_credible_interval() {
        let best = at(1.0);
        let bounds = (0.0, 10.0);
        let jack = Some(("jackknife over 5 runs", [0.5, 1.6]));
        // Without misfit the resampling interval does not compete; a wider profile does.
        let h = headline(0, &best, 0.1, None, jack, false, bounds);
        assert_eq!((h.kind.as_str(), h.ci95), ("linearised", [0.9, 1.1]));
        let h = headline(0, &best, 0.1, Some([0.85, 1.2]), jack, false, bounds);
        assert_eq!((h.kind.as_str(), h.ci95), ("profile", [0.85, 1.2]));
        // A profile end the grid did not reach is no interval.
        let h = headline(0, &best, 0.1, Some([f64::NAN, 1.2]), None, false, bounds);
        assert_eq!(h.kind, "linearised");
        // Under misfit the wider resampling interval is the headline, clipped to the bounds.
        let h = headline(0, &best, 0.1, Some([0.85, 1.2]), jack, true, (0.7, 10.0));
        assert_eq!(
            (h.kind.as_str(), h.ci95),
            ("jackknife over 5 runs", [0.7, 1.6])
        );
        // … but not a narrower one.
        let narrow = Some(("jackknife over 5 runs", [0.95, 1.05]));
        let h = headline(0, &best, 0.1, None, narrow, true, bounds);
        assert_eq!(h.kind, "linearised");
    }
}
