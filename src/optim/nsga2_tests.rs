//! Unit tests of NSGA-II: selection, crossover and mutation, constraint handling, and the
//! front it reaches on known problems.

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
        let mut nsga = Nsga2::new(Space::real(n), Nsga2Settings::default(), 6000, seed).unwrap();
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
