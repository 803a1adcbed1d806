//! argmin's Nelder-Mead and particle swarm behind the ask/tell interface.
//!
//! argmin's solvers pull costs from a `CostFunction`; ask/tell pushes them. The adapter runs the
//! argmin `Executor` on its own thread with a cost function that sends each batch of parameter
//! vectors (one for Nelder-Mead, the whole swarm for PSO through `bulk_cost`) down a channel
//! and blocks until the costs come back. `ask` receives that batch, `tell` answers it. The
//! solver therefore runs unmodified and stays deterministic: it sees exactly the sequence of
//! costs it is told.
//!
//! Bounds: the solvers work in the unit cube of the study's design space. Particle swarm takes
//! the box as its search window (argmin clamps positions to it). Nelder-Mead is unbounded, so
//! its vertices live in ℝⁿ and are folded into [0, 1] by reflection at the bounds
//! ([`fold_unit`]), a continuous map that is the identity inside the box: the bound is
//! enforced through the parameter space, not by a penalty.
//!
//! Budget: the adapter stops handing out batches once the next batch would exceed the budget
//! (a swarm generation is never cut in half), then shuts the solver down.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::sync::Mutex;
use std::thread::JoinHandle;

use argmin::core::{CostFunction, Error as ArgminError, Executor, SyncAlias};
use argmin::solver::neldermead::NelderMead as ArgminNelderMead;
use argmin::solver::particleswarm::ParticleSwarm as ArgminPso;
use serde::{Deserialize, Serialize};

use super::types::{rng_from, OptimError, Optimiser, Outcome, Point, Space};

/// Folds a real number into [0, 1] by repeated reflection at 0 and 1 (a triangle wave of
/// period 2): identity on [0, 1], continuous everywhere.
#[must_use]
pub fn fold_unit(z: f64) -> f64 {
    if !z.is_finite() {
        return 0.5;
    }
    let m = z.rem_euclid(2.0);
    if m <= 1.0 {
        m
    } else {
        2.0 - m
    }
}

/// A request from the solver thread: a batch of parameter vectors.
type Batch = Vec<Vec<f64>>;

/// The cost function the solver thread sees.
struct Bridge {
    requests: SyncSender<Batch>,
    answers: Mutex<Receiver<Vec<f64>>>,
    /// Map from solver parameters to the unit cube.
    fold: bool,
    /// Calls the solver makes before it can take an error (Nelder-Mead's `init` unwraps).
    calls: Mutex<usize>,
    infallible_calls: usize,
}

impl Bridge {
    fn ask(&self, params: Batch) -> Result<Vec<f64>, ArgminError> {
        let first = {
            let mut c = self.calls.lock().map_err(|_| stopped())?;
            *c += 1;
            *c <= self.infallible_calls
        };
        let sent = self.requests.send(params.clone()).is_ok();
        let answer = if sent {
            self.answers.lock().map_err(|_| stopped())?.recv().ok()
        } else {
            None
        };
        match answer {
            Some(costs) => Ok(costs),
            // The driver has stopped. During Nelder-Mead's initial simplex argmin unwraps the
            // cost, so answer +∞ there; the solver then stops at its first iteration.
            None if first => Ok(vec![f64::INFINITY; params.len()]),
            None => Err(stopped()),
        }
    }

    fn map(&self, p: &[f64]) -> Vec<f64> {
        if self.fold {
            p.iter().map(|&z| fold_unit(z)).collect()
        } else {
            p.to_vec()
        }
    }
}

fn stopped() -> ArgminError {
    ArgminError::msg("the study stopped asking")
}

impl CostFunction for Bridge {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, param: &Vec<f64>) -> Result<f64, ArgminError> {
        Ok(self.ask(vec![self.map(param)])?[0])
    }

    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, ArgminError>
    where
        P: std::borrow::Borrow<Vec<f64>> + SyncAlias,
        f64: argmin::core::SendAlias,
        Self: SyncAlias,
    {
        self.ask(params.iter().map(|p| self.map(p.borrow())).collect())
    }
}

/// Drives an argmin solver thread through ask/tell.
struct Driver {
    name: &'static str,
    requests: Option<Receiver<Batch>>,
    answers: Option<SyncSender<Vec<f64>>>,
    thread: Option<JoinHandle<Result<(), String>>>,
    asked: usize,
    pending: usize,
    budget: usize,
}

impl Driver {
    fn start<F>(name: &'static str, budget: usize, fold: bool, infallible: usize, run: F) -> Self
    where
        F: FnOnce(Bridge) -> Result<(), String> + Send + 'static,
    {
        let (req_tx, req_rx) = sync_channel::<Batch>(0);
        let (ans_tx, ans_rx) = sync_channel::<Vec<f64>>(1);
        let bridge = Bridge {
            requests: req_tx,
            answers: Mutex::new(ans_rx),
            fold,
            calls: Mutex::new(0),
            infallible_calls: infallible,
        };
        let thread = std::thread::spawn(move || run(bridge));
        Self {
            name,
            requests: Some(req_rx),
            answers: Some(ans_tx),
            thread: Some(thread),
            asked: 0,
            pending: 0,
            budget,
        }
    }

    /// Stops the solver thread and reports its error, if any.
    fn shut_down(&mut self) -> Result<(), OptimError> {
        self.requests = None;
        self.answers = None;
        if let Some(t) = self.thread.take() {
            match t.join() {
                Ok(Ok(())) => {}
                Ok(Err(e)) if e.contains("the study stopped asking") => {}
                Ok(Err(e)) => return Err(OptimError::Solver(format!("{}: {e}", self.name))),
                Err(_) => {
                    return Err(OptimError::Solver(format!(
                        "{}: the solver thread panicked",
                        self.name
                    )))
                }
            }
        }
        Ok(())
    }

    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        let Some(rx) = &self.requests else {
            return Ok(Vec::new());
        };
        match rx.recv() {
            Ok(batch) if self.asked + batch.len() <= self.budget => {
                self.asked += batch.len();
                self.pending = batch.len();
                Ok(batch.into_iter().map(Point::continuous).collect())
            }
            // Budget reached, or the solver finished (converged or hit its iteration cap).
            _ => {
                self.shut_down()?;
                Ok(Vec::new())
            }
        }
    }

    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        if outcomes.len() != self.pending {
            return Err(OptimError::Mismatch {
                asked: self.pending,
                told: outcomes.len(),
            });
        }
        self.pending = 0;
        // NaN would break argmin's sorting: a NaN cost is the worst cost.
        let costs = outcomes
            .iter()
            .map(|o| {
                if o.penalised.is_nan() {
                    f64::INFINITY
                } else {
                    o.penalised
                }
            })
            .collect();
        if let Some(tx) = &self.answers {
            if tx.send(costs).is_err() {
                self.shut_down()?;
            }
        }
        Ok(())
    }
}

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.shut_down();
    }
}

/// Nelder-Mead settings (argmin's defaults for the coefficients).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NelderMeadSettings {
    /// Initial simplex edge along each axis, in unit-cube coordinates.
    pub initial_step: f64,
    /// Stop when the standard deviation of the simplex costs falls below this. The default, 0,
    /// runs to the budget: with the bounds folded into the box, two vertices mirrored about a
    /// bound have equal costs, and a positive tolerance can then stop the simplex before it
    /// reaches an optimum on the bound.
    pub sd_tolerance: f64,
}

impl Default for NelderMeadSettings {
    fn default() -> Self {
        Self {
            initial_step: 0.1,
            sd_tolerance: 0.0,
        }
    }
}

/// argmin's Nelder-Mead in ask/tell form (one point per batch).
pub struct NelderMead(Driver);

impl NelderMead {
    /// Starts the solver from `start` (unit cube) with a right-angled initial simplex.
    ///
    /// # Errors
    /// Categorical genes, an empty space, a budget below n + 1, or bad settings.
    pub fn new(
        space: &Space,
        start: &Point,
        settings: &NelderMeadSettings,
        budget: usize,
    ) -> Result<Self, OptimError> {
        let n = space.n_continuous();
        if !space.categorical.is_empty() {
            return Err(OptimError::Unsupported {
                method: "nelder_mead",
                what: "categorical variables (use method = \"enumerate\" with it as the inner \
                       method, or differential_evolution / nsga2)"
                    .into(),
            });
        }
        if n == 0 {
            return Err(OptimError::Unsupported {
                method: "nelder_mead",
                what: "a study without continuous variables".into(),
            });
        }
        if settings.initial_step.is_nan()
            || settings.initial_step <= 0.0
            || settings.initial_step > 0.5
        {
            return Err(OptimError::Setting {
                key: "initial_step",
                value: settings.initial_step.to_string(),
                reason: "must be in (0, 0.5] (unit-cube coordinates)".into(),
            });
        }
        if !(settings.sd_tolerance.is_finite() && settings.sd_tolerance >= 0.0) {
            return Err(OptimError::Setting {
                key: "sd_tolerance",
                value: settings.sd_tolerance.to_string(),
                reason: "must be finite and ≥ 0".into(),
            });
        }
        if budget < n + 1 {
            return Err(OptimError::Setting {
                key: "budget",
                value: budget.to_string(),
                reason: format!("Nelder-Mead needs at least n + 1 = {} evaluations", n + 1),
            });
        }
        let x0 = start.unit.clone();
        let mut simplex = vec![x0.clone()];
        for i in 0..n {
            let mut v = x0.clone();
            // Step inwards so the first simplex lies inside the box.
            v[i] += if x0[i] + settings.initial_step <= 1.0 {
                settings.initial_step
            } else {
                -settings.initial_step
            };
            simplex.push(v);
        }
        let tol = settings.sd_tolerance;
        let max_iters = budget as u64;
        Ok(Self(Driver::start(
            "nelder_mead",
            budget,
            true,
            n + 1,
            move |bridge| {
                let solver = ArgminNelderMead::new(simplex)
                    .with_sd_tolerance(tol)
                    .map_err(|e| e.to_string())?;
                Executor::new(bridge, solver)
                    .configure(|s| s.max_iters(max_iters))
                    .run()
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        )))
    }
}

impl Optimiser for NelderMead {
    fn name(&self) -> &'static str {
        "nelder_mead"
    }
    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        self.0.ask()
    }
    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        self.0.tell(outcomes)
    }
}

/// Particle-swarm settings (argmin's defaults: inertia 1/(2 ln 2), cognitive and social
/// 0.5 + ln 2, from Zambrano-Bigiarini et al. 2013, SPSO 2011).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParticleSwarmSettings {
    /// Swarm size (one batch per generation).
    pub particles: usize,
    /// Weight of a particle's previous velocity in its next one (–; default 1/(2 ln 2)).
    pub inertia: f64,
    /// Pull towards each particle's best.
    pub cognitive: f64,
    /// Pull towards the swarm's best.
    pub social: f64,
}

impl Default for ParticleSwarmSettings {
    fn default() -> Self {
        Self {
            particles: 20,
            inertia: 1.0 / (2.0 * std::f64::consts::LN_2),
            cognitive: 0.5 + std::f64::consts::LN_2,
            social: 0.5 + std::f64::consts::LN_2,
        }
    }
}

/// argmin's particle swarm in ask/tell form (one swarm generation per batch).
pub struct ParticleSwarm(Driver);

impl ParticleSwarm {
    /// Starts a seeded swarm on the unit cube.
    ///
    /// # Errors
    /// Categorical genes, an empty space, a budget below one swarm, or bad settings.
    pub fn new(
        space: &Space,
        settings: &ParticleSwarmSettings,
        budget: usize,
        seed: u64,
    ) -> Result<Self, OptimError> {
        let n = space.n_continuous();
        if !space.categorical.is_empty() {
            return Err(OptimError::Unsupported {
                method: "particle_swarm",
                what: "categorical variables (use method = \"enumerate\" with it as the inner \
                       method, or differential_evolution / nsga2)"
                    .into(),
            });
        }
        if n == 0 {
            return Err(OptimError::Unsupported {
                method: "particle_swarm",
                what: "a study without continuous variables".into(),
            });
        }
        if settings.particles < 2 {
            return Err(OptimError::Setting {
                key: "particles",
                value: settings.particles.to_string(),
                reason: "must be ≥ 2".into(),
            });
        }
        if budget < settings.particles {
            return Err(OptimError::Setting {
                key: "budget",
                value: budget.to_string(),
                reason: format!("must cover at least one swarm of {}", settings.particles),
            });
        }
        for (key, v, hi) in [
            ("inertia", settings.inertia, 2.0),
            ("cognitive", settings.cognitive, 10.0),
            ("social", settings.social, 10.0),
        ] {
            if !(0.0..=hi).contains(&v) {
                return Err(OptimError::Setting {
                    key,
                    value: v.to_string(),
                    reason: format!("must lie in [0, {hi}]"),
                });
            }
        }
        let s = settings.clone();
        let rng = rng_from(seed, 0x0050_534f);
        let max_iters = (budget / settings.particles) as u64;
        Ok(Self(Driver::start(
            "particle_swarm",
            budget,
            false,
            0,
            move |bridge| {
                let solver = ArgminPso::new((vec![0.0; n], vec![1.0; n]), s.particles)
                    .with_rng_generator(rng)
                    .with_inertia_factor(s.inertia)
                    .and_then(|p| p.with_cognitive_factor(s.cognitive))
                    .and_then(|p| p.with_social_factor(s.social))
                    .map_err(|e| e.to_string())?;
                Executor::new(bridge, solver)
                    .configure(|st| st.max_iters(max_iters))
                    .run()
                    .map(|_| ())
                    .map_err(|e| e.to_string())
            },
        )))
    }
}

impl Optimiser for ParticleSwarm {
    fn name(&self) -> &'static str {
        "particle_swarm"
    }
    fn ask(&mut self) -> Result<Vec<Point>, OptimError> {
        self.0.ask()
    }
    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError> {
        self.0.tell(outcomes)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn drive(opt: &mut dyn Optimiser, f: impl Fn(&[f64]) -> f64) -> (usize, f64, Vec<f64>) {
        let (mut n, mut best, mut arg) = (0, f64::INFINITY, Vec::new());
        loop {
            let pts = opt.ask().unwrap();
            if pts.is_empty() {
                return (n, best, arg);
            }
            let out: Vec<Outcome> = pts
                .iter()
                .map(|p| {
                    let v = f(&p.unit);
                    if v < best {
                        best = v;
                        arg = p.unit.clone();
                    }
                    Outcome::scalar(v)
                })
                .collect();
            n += pts.len();
            opt.tell(&out).unwrap();
        }
    }

    #[test]
    fn fold_is_identity_inside_and_reflects_outside() {
        assert_abs_diff_eq!(fold_unit(0.3), 0.3, epsilon = 1e-15);
        assert_abs_diff_eq!(fold_unit(1.2), 0.8, epsilon = 1e-12);
        assert_abs_diff_eq!(fold_unit(-0.2), 0.2, epsilon = 1e-12);
        assert_abs_diff_eq!(fold_unit(2.3), 0.3, epsilon = 1e-12);
    }

    #[test]
    fn nelder_mead_finds_an_interior_minimum_within_budget() {
        let space = Space::real(2);
        let start = Point::continuous(vec![0.2, 0.8]);
        let mut nm = NelderMead::new(&space, &start, &NelderMeadSettings::default(), 300).unwrap();
        let (n, best, x) = drive(&mut nm, |x| {
            (x[0] - 0.6).powi(2) + 3.0 * (x[1] - 0.3).powi(2)
        });
        assert!(n <= 300);
        assert!(best < 1e-8, "best {best}");
        assert_abs_diff_eq!(x[0], 0.6, epsilon = 1e-3);
        assert_abs_diff_eq!(x[1], 0.3, epsilon = 1e-3);
    }

    #[test]
    fn nelder_mead_respects_bounds_at_a_boundary_optimum() {
        // Unconstrained optimum at (1.4, 0.5): the bounded optimum is (1, 0.5).
        let space = Space::real(2);
        let mut nm = NelderMead::new(
            &space,
            &Point::continuous(vec![0.5, 0.5]),
            &NelderMeadSettings::default(),
            400,
        )
        .unwrap();
        let (_, _, x) = drive(&mut nm, |x| {
            assert!(x.iter().all(|v| (0.0..=1.0).contains(v)));
            (x[0] - 1.4).powi(2) + (x[1] - 0.5).powi(2)
        });
        assert_abs_diff_eq!(x[0], 1.0, epsilon = 2e-3);
        assert_abs_diff_eq!(x[1], 0.5, epsilon = 2e-3);
    }

    #[test]
    fn particle_swarm_is_seeded_and_finds_the_minimum() {
        let space = Space::real(3);
        let s = ParticleSwarmSettings::default();
        let f = |x: &[f64]| x.iter().map(|v| (v - 0.25).powi(2)).sum::<f64>();
        let mut a = ParticleSwarm::new(&space, &s, 2000, 7).unwrap();
        let (n, best, _) = drive(&mut a, f);
        assert!(n <= 2000 && n % s.particles == 0);
        assert!(best < 1e-6, "best {best}");
        let mut b = ParticleSwarm::new(&space, &s, 2000, 7).unwrap();
        let mut c = ParticleSwarm::new(&space, &s, 2000, 8).unwrap();
        let pa = a_first(&mut b);
        assert_eq!(
            pa,
            a_first(&mut ParticleSwarm::new(&space, &s, 2000, 7).unwrap())
        );
        assert_ne!(pa, a_first(&mut c));
    }

    fn a_first(o: &mut ParticleSwarm) -> Vec<Vec<f64>> {
        o.ask().unwrap().into_iter().map(|p| p.unit).collect()
    }

    #[test]
    fn dropping_mid_run_stops_the_solver_thread() {
        let space = Space::real(2);
        let mut nm = NelderMead::new(
            &space,
            &Point::continuous(vec![0.5, 0.5]),
            &NelderMeadSettings::default(),
            100,
        )
        .unwrap();
        assert_eq!(nm.ask().unwrap().len(), 1);
        // Dropping joins the solver thread, which is blocked waiting for an answer: it must
        // return. Run it on a helper thread so a regression (a hang) fails here after a
        // generous minute instead of hanging the test run.
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            drop(nm);
            let _ = tx.send(());
        });
        assert!(
            rx.recv_timeout(std::time::Duration::from_secs(60)).is_ok(),
            "dropping a Nelder-Mead mid-run did not stop its solver thread"
        );
    }
}
