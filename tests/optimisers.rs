//! Every optimiser and sampler on functions with known optima, through the same evaluator and
//! ask/tell loop the studies use; the evaluator's cache, failure policy and thread-count
//! determinism on analytic problems.

use std::sync::atomic::{AtomicUsize, Ordering};

use approx::assert_abs_diff_eq;
use robosalmon::eval::{
    Bound, Constraint, EvalFailure, Evaluator, FailurePolicies, FailurePolicy, Objective, Problem,
    Record, Scoring, Status,
};
use robosalmon::optim::argmin_adapter::{
    NelderMead, NelderMeadSettings, ParticleSwarm, ParticleSwarmSettings,
};
use robosalmon::optim::de::{DeSettings, DifferentialEvolution};
use robosalmon::optim::doe::{morris_indices, Grid, LatinHypercube, Morris, Sobol};
use robosalmon::optim::enumerate::Enumerate;
use robosalmon::optim::nsga2::{Nsga2, Nsga2Settings};
use robosalmon::optim::pareto::hypervolume_2d;
use robosalmon::optim::{Continuous, OptimError, Optimiser, Point, Space};
use robosalmon::study::{best_index, drive, NoProgress};

/// Analytic problems on the unit cube. Metric 0 is the function, metric 1 a second objective.
struct Analytic {
    names: Vec<String>,
    f: fn(&Point) -> Result<Vec<f64>, String>,
    calls: AtomicUsize,
}

impl Analytic {
    fn new(f: fn(&Point) -> Result<Vec<f64>, String>) -> Self {
        Self {
            names: vec!["f".into(), "g".into()],
            f,
            calls: AtomicUsize::new(0),
        }
    }
}

impl Problem for Analytic {
    fn metric_names(&self) -> &[String] {
        &self.names
    }
    fn evaluate(
        &self,
        p: &Point,
        _deadline: Option<robosalmon::sim::Deadline>,
    ) -> Result<Vec<f64>, EvalFailure> {
        self.calls.fetch_add(1, Ordering::Relaxed);
        (self.f)(p).map_err(EvalFailure::from)
    }
}

/// Shifted sphere, optimum 0 at (0.3, 0.7, 0.55).
fn sphere(p: &Point) -> Result<Vec<f64>, String> {
    let c = [0.3, 0.7, 0.55];
    let f = p.unit.iter().zip(c).map(|(x, c)| (x - c).powi(2)).sum();
    Ok(vec![f, 0.0])
}

/// Rosenbrock on [−2, 2]² mapped to the unit square: optimum at u = (0.75, 0.75).
fn rosenbrock(p: &Point) -> Result<Vec<f64>, String> {
    let (x, y) = (4.0 * p.unit[0] - 2.0, 4.0 * p.unit[1] - 2.0);
    Ok(vec![(1.0 - x).powi(2) + 100.0 * (y - x * x).powi(2), 0.0])
}

/// ZDT1 (Zitzler, Deb & Thiele 2000), n = 6: front f2 = 1 − √f1 at g = 1.
fn zdt1(p: &Point) -> Result<Vec<f64>, String> {
    let f1 = p.unit[0];
    let g = 1.0 + 9.0 * p.unit[1..].iter().sum::<f64>() / (p.unit.len() - 1) as f64;
    Ok(vec![f1, g * (1.0 - (f1 / g).sqrt())])
}

fn minimise(index: usize) -> Objective {
    Objective {
        target: None,
        metric: ["f", "g"][index].into(),
        index,
        sign: 1.0,
        weight: 1.0,
        scale: 1.0,
    }
}

fn scoring(objectives: Vec<Objective>, multi: bool) -> Scoring {
    Scoring {
        objectives,
        constraints: Vec::new(),
        policy: FailurePolicies::default(),
        failure_penalty: 0.0,
        constraint_penalty: 100.0,
        multi_objective: multi,
    }
}

fn run(
    problem: &Analytic,
    sc: Scoring,
    opt: &mut dyn Optimiser,
    budget: usize,
    threads: usize,
) -> Vec<Record> {
    let mut ev = Evaluator::new(problem, sc, threads).unwrap();
    drive(opt, &mut ev, budget, &NoProgress).unwrap();
    ev.records().to_vec()
}

fn best(records: &[Record]) -> &Record {
    &records[best_index(records).expect("a successful evaluation")]
}

#[test]
fn nelder_mead_finds_the_sphere_and_rosenbrock_optima() {
    let p = Analytic::new(sphere);
    let mut nm = NelderMead::new(
        &Space::real(3),
        &Point::continuous(vec![0.9, 0.1, 0.5]),
        &NelderMeadSettings::default(),
        400,
    )
    .unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut nm, 400, 2);
    assert!(r.len() <= 400);
    let b = best(&r);
    assert!(b.metrics[0] < 1e-8, "sphere best {}", b.metrics[0]);
    let p = Analytic::new(rosenbrock);
    let mut nm = NelderMead::new(
        &Space::real(2),
        &Point::continuous(vec![0.2, 0.9]),
        &NelderMeadSettings::default(),
        600,
    )
    .unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut nm, 600, 2);
    let b = best(&r);
    // Tolerance: 1e-3 in the unit square is 4e-3 in x, y.
    assert_abs_diff_eq!(b.point.unit[0], 0.75, epsilon = 1e-3);
    assert_abs_diff_eq!(b.point.unit[1], 0.75, epsilon = 1e-3);
}

#[test]
fn particle_swarm_finds_the_sphere_optimum() {
    let p = Analytic::new(sphere);
    let mut pso =
        ParticleSwarm::new(&Space::real(3), &ParticleSwarmSettings::default(), 1000, 3).unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut pso, 1000, 2);
    assert!(best(&r).metrics[0] < 1e-5, "best {}", best(&r).metrics[0]);
}

#[test]
fn differential_evolution_finds_rosenbrock_and_honours_a_constraint() {
    let p = Analytic::new(rosenbrock);
    let mut de =
        DifferentialEvolution::new(Space::real(2), DeSettings::default(), 2000, 1).unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut de, 2000, 2);
    let b = best(&r);
    assert!(b.metrics[0] < 1e-4, "rosenbrock best {}", b.metrics[0]);
    // Sphere with u₀ ≥ 0.5 as a constraint on metric 1 = u₀: optimum at (0.5, 0.7, 0.55).
    fn sphere_u0(p: &Point) -> Result<Vec<f64>, String> {
        Ok(vec![sphere(p)?[0], p.unit[0]])
    }
    let p = Analytic::new(sphere_u0);
    let mut sc = scoring(vec![minimise(0)], false);
    sc.constraints.push(Constraint {
        metric: "g".into(),
        index: 1,
        min: Some(0.5),
        max: None,
        scale: 1.0,
    });
    let mut de =
        DifferentialEvolution::new(Space::real(3), DeSettings::default(), 3000, 2).unwrap();
    let r = run(&p, sc, &mut de, 3000, 2);
    let b = best(&r);
    assert_abs_diff_eq!(b.outcome.violation, 0.0);
    assert_abs_diff_eq!(b.point.unit[0], 0.5, epsilon = 2e-3);
    assert_abs_diff_eq!(b.metrics[0], 0.04, epsilon = 2e-3);
}

#[test]
fn nsga2_approaches_the_zdt1_front() {
    let p = Analytic::new(zdt1);
    let space = Space::real(6);
    let mut ga = Nsga2::new(space, Nsga2Settings::default(), 4000, 5).unwrap();
    let r = run(
        &p,
        scoring(vec![minimise(0), minimise(1)], true),
        &mut ga,
        4000,
        2,
    );
    let (front, chosen) = robosalmon::study::pareto(&r);
    let pts: Vec<[f64; 2]> = front
        .iter()
        .map(|&i| [r[i].metrics[0], r[i].metrics[1]])
        .collect();
    let hv = hypervolume_2d(&pts, [1.1, 1.1]);
    // The true front's hypervolume with this reference is 1.1² − 1/3 ≈ 0.877.
    assert!(hv > 0.80, "hypervolume {hv}");
    assert!(chosen.is_some_and(|c| front.contains(&c)));
}

#[test]
fn enumerate_picks_the_right_category_with_an_inner_nelder_mead() {
    // f = (u − c/4)² + c/10 for category c: optimum at c = 0, u = 0.
    fn f(p: &Point) -> Result<Vec<f64>, String> {
        let c = p.level[0] as f64;
        Ok(vec![(p.unit[0] - c / 4.0).powi(2) + c / 10.0, 0.0])
    }
    let p = Analytic::new(f);
    let space = Space {
        continuous: vec![Continuous::Real],
        categorical: vec![3],
    };
    let factory = |s: &Space, b: usize| -> Result<Box<dyn Optimiser>, OptimError> {
        Ok(Box::new(NelderMead::new(
            s,
            &Point::continuous(vec![0.5]),
            &NelderMeadSettings::default(),
            b,
        )?))
    };
    let mut e = Enumerate::new(&space, 300, &factory).unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut e, 300, 2);
    let b = best(&r);
    assert_eq!(b.point.level, vec![0]);
    let lv0: Vec<(f64, f64)> = r
        .iter()
        .filter(|x| x.point.level[0] == 0)
        .map(|x| (x.point.unit[0], x.metrics[0]))
        .collect();
    assert!(b.point.unit[0] < 2e-3, "{:?} {lv0:?}", b.point);
}

#[test]
fn samplers_cover_the_space_and_find_the_best_cell() {
    let p = Analytic::new(sphere);
    let sc = || scoring(vec![minimise(0)], false);
    // Grid of 11³ includes (0.3, 0.7, 0.5): f = 0.05² exactly.
    let mut g = Grid::new(Space::real(3), 11).unwrap();
    let r = run(&p, sc(), &mut g, 2000, 2);
    assert_eq!(r.len(), 1331);
    assert_abs_diff_eq!(best(&r).metrics[0], 0.0025, epsilon = 1e-12);
    // LHS and Sobol': 512 points get within 0.1 of the optimum in every coordinate.
    for opt in [
        Box::new(LatinHypercube::new(Space::real(3), 512, 9).unwrap()) as Box<dyn Optimiser>,
        Box::new(Sobol::new(Space::real(3), 512, 9, true).unwrap()),
    ] {
        let mut opt = opt;
        let r = run(&p, sc(), opt.as_mut(), 512, 2);
        assert_eq!(r.len(), 512);
        assert!(best(&r).metrics[0] < 0.01, "{}", opt.name());
    }
}

#[test]
fn morris_ranks_a_linear_function_exactly() {
    // y = 3 u₀ − 1 u₁ + 0 u₂: μ* = |aᵢ|, σ = 0.
    fn lin(p: &Point) -> Result<Vec<f64>, String> {
        Ok(vec![3.0 * p.unit[0] - p.unit[1], 0.0])
    }
    let p = Analytic::new(lin);
    let mut m = Morris::new(Space::real(3), 10, 4, 2).unwrap();
    let r = run(&p, scoring(vec![minimise(0)], false), &mut m, 40, 2);
    let pts: Vec<Point> = r.iter().map(|x| x.point.clone()).collect();
    let y: Vec<f64> = r.iter().map(|x| x.metrics[0]).collect();
    let idx = morris_indices(3, &pts, &y);
    for (i, a) in [3.0, 1.0, 0.0].into_iter().enumerate() {
        assert_abs_diff_eq!(idx[i].mu_star, a, epsilon = 1e-9);
        assert_abs_diff_eq!(idx[i].sigma, 0.0, epsilon = 1e-9);
    }
}

#[test]
fn results_are_bit_identical_for_one_and_two_threads() {
    let p = Analytic::new(rosenbrock);
    let go = |threads| {
        let mut de =
            DifferentialEvolution::new(Space::real(2), DeSettings::default(), 400, 4).unwrap();
        run(&p, scoring(vec![minimise(0)], false), &mut de, 400, threads)
    };
    let (a, b) = (go(1), go(2));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.point, y.point);
        assert_eq!(x.metrics[0].to_bits(), y.metrics[0].to_bits());
        assert_eq!(x.cached_from, y.cached_from);
    }
}

#[test]
fn repeated_designs_are_answered_from_the_cache() {
    let p = Analytic::new(sphere);
    let mut ev = Evaluator::new(&p, scoring(vec![minimise(0)], false), 2).unwrap();
    let a = Point::continuous(vec![0.1, 0.2, 0.3]);
    let b = Point::continuous(vec![0.4, 0.5, 0.6]);
    // Duplicates inside a batch and across batches.
    ev.evaluate(vec![a.clone(), b.clone(), a.clone()], &|_| {})
        .unwrap();
    let out = ev.evaluate(vec![b.clone(), a.clone()], &|_| {}).unwrap();
    assert_eq!(p.calls.load(Ordering::Relaxed), 2);
    let c = ev.counts();
    assert_eq!((c.evaluated, c.cache_hits), (2, 3));
    let r = ev.records();
    assert_eq!(r[2].cached_from, Some(0));
    assert_eq!(r[3].cached_from, Some(1));
    assert_eq!(out[1].penalised.to_bits(), r[0].outcome.penalised.to_bits());
}

fn fails_left(p: &Point) -> Result<Vec<f64>, String> {
    if p.unit[0] < 0.5 {
        Err("diverged (test)".into())
    } else {
        Ok(vec![p.unit[0], f64::NAN])
    }
}

#[test]
fn failures_are_recorded_and_scored_by_the_declared_policy() {
    let p = Analytic::new(fails_left);
    let pts = vec![Point::continuous(vec![0.2]), Point::continuous(vec![0.8])];
    // worst
    let mut ev = Evaluator::new(&p, scoring(vec![minimise(0)], false), 1).unwrap();
    let out = ev.evaluate(pts.clone(), &|_| {}).unwrap();
    assert!(out[0].penalised.is_infinite() && out[0].violation.is_infinite());
    assert_abs_diff_eq!(out[1].penalised, 0.8);
    assert_eq!(
        ev.records()[0].status,
        Status::Failed(EvalFailure::from("diverged (test)".to_string()))
    );
    assert_eq!(ev.counts().failed, 1);
    // penalty
    let mut sc = scoring(vec![minimise(0)], false);
    sc.policy = FailurePolicies::all(FailurePolicy::Penalty);
    sc.failure_penalty = 1e3;
    let mut ev = Evaluator::new(&p, sc, 1).unwrap();
    let out = ev.evaluate(pts.clone(), &|_| {}).unwrap();
    assert_abs_diff_eq!(out[0].penalised, 1e3);
    // a NaN metric that an objective needs is a failure, not a number
    let mut sc = scoring(vec![minimise(1)], false);
    sc.objectives[0].metric = "g".into();
    let mut ev = Evaluator::new(&p, sc, 1).unwrap();
    ev.evaluate(vec![Point::continuous(vec![0.9])], &|_| {})
        .unwrap();
    assert!(
        matches!(&ev.records()[0].status, Status::Failed(r) if r.to_string().contains("`g` is NaN"))
    );
    // abort
    let mut sc = scoring(vec![minimise(0)], false);
    sc.policy = FailurePolicies::all(FailurePolicy::Abort);
    let mut ev = Evaluator::new(&p, sc, 1).unwrap();
    let e = ev.evaluate(pts, &|_| {}).unwrap_err().to_string();
    assert!(
        e.contains("evaluation 0 failed") && e.contains("diverged"),
        "{e}"
    );
}

#[test]
fn per_level_constraint_bounds_use_the_selected_level() {
    fn f(p: &Point) -> Result<Vec<f64>, String> {
        Ok(vec![0.0, 5.0 + p.level[0] as f64])
    }
    let p = Analytic::new(f);
    let mut sc = scoring(vec![minimise(0)], false);
    sc.constraints.push(Constraint {
        metric: "g".into(),
        index: 1,
        min: None,
        max: Some(Bound::PerLevel {
            gene: 0,
            values: vec![6.0, 5.5],
        }),
        scale: 0.5,
    });
    let mut ev = Evaluator::new(&p, sc, 1).unwrap();
    let pts = vec![
        Point {
            unit: vec![],
            level: vec![0],
        },
        Point {
            unit: vec![],
            level: vec![1],
        },
    ];
    let out = ev.evaluate(pts, &|_| {}).unwrap();
    assert_abs_diff_eq!(out[0].violation, 0.0);
    assert_abs_diff_eq!(out[1].violation, 1.0, epsilon = 1e-12); // (6 − 5.5) / 0.5
}
