use super::*;
use approx::assert_abs_diff_eq;

fn specs() -> (VehicleSpec, VehicleSpec) {
    (
        VehicleSpec::load("tendon").unwrap(),
        VehicleSpec::load("propeller").unwrap(),
    )
}

fn file(text: &str) -> UncertaintyFile {
    toml::from_str(text).unwrap()
}

/// Resolves against the named shipped vehicles, labelled.
fn resolve_with(text: &str, named: &[(&str, &str)]) -> Result<Uncertainty, String> {
    let specs: Vec<VehicleSpec> = named
        .iter()
        .map(|(_, n)| VehicleSpec::load(n).unwrap())
        .collect();
    let vehicles: Vec<VehicleRef<'_>> = named
        .iter()
        .zip(&specs)
        .map(|((label, _), spec)| VehicleRef { label, spec })
        .collect();
    Uncertainty::resolve(&file(text), Path::new("."), &vehicles)
}

fn resolve(text: &str) -> Result<Uncertainty, String> {
    resolve_with(
        text,
        &[("tendon drive", "tendon"), ("propeller", "propeller")],
    )
}

#[test]
fn patterns_match_any_text_between_their_parts() {
    assert!(matches_pattern("hull.*", "hull.mass_kg"));
    assert!(matches_pattern("*", "servo.motor.resistance_ohm"));
    assert!(matches_pattern("*.x_m", "parts.tail.x_m"));
    assert!(matches_pattern(
        "servo.*.resistance_ohm",
        "servo.motor.resistance_ohm"
    ));
    assert!(!matches_pattern("hull.*", "tail.hull_x"));
    assert!(!matches_pattern("a*b*c", "acb"));
    assert!(matches_pattern("hull.mass_kg", "hull.mass_kg"));
}

#[test]
fn hull_and_water_are_one_parameter_other_keys_one_per_vehicle() {
    let u = resolve_with(
        "samples = 8\nseed = 1\n[[parameters]]\nkey = \"hull.surge_drag_coefficient\"\n[[parameters]]\nkey = \"environment.water_density_kg_m3\"\n[[parameters]]\nkey = \"thrust.lighthill_beta\"\n",
        &[("a", "tendon"), ("p", "propeller"), ("b", "tendon")],
    )
    .unwrap();
    let names: Vec<&str> = u.parameters.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "hull.surge_drag_coefficient",
            "environment.water_density_kg_m3",
            "thrust.lighthill_beta [a]",
            "thrust.lighthill_beta [b]"
        ]
    );
    assert_eq!(u.parameters[0].vehicles, [0, 1, 2]);
    assert_eq!(u.parameters[1].vehicles, [0, 1, 2]);
    assert_eq!(u.parameters[2].vehicles, [0]);
    assert_eq!(u.parameters[3].vehicles, [2]);
    assert_eq!(
        u.parameters[0].distribution,
        Distribution::Uniform { lo: 0.05, hi: 0.25 }
    );
    // Every vehicle gets the hull's one sampled value; the two tails' β are two unknowns.
    let s = u.sample().unwrap();
    let a = u.assignments(0, &s.values[3]).unwrap();
    let p = u.assignments(1, &s.values[3]).unwrap();
    let b = u.assignments(2, &s.values[3]).unwrap();
    assert_eq!((&a[0], &a[1]), (&p[0], &p[1]));
    assert_eq!((&a[0], &a[1]), (&b[0], &b[1]));
    assert_eq!((a.len(), p.len(), b.len()), (3, 2, 3));
    assert_ne!(a[2].value, b[2].value);
    // Named for one vehicle, a per-vehicle key is that vehicle's only.
    let u = resolve_with(
        "samples = 8\nseed = 1\n[[parameters]]\nkey = \"thrust.lighthill_beta\"\nvehicle = \"b\"\n",
        &[("a", "tendon"), ("b", "tendon")],
    )
    .unwrap();
    assert_eq!(u.parameters[0].vehicles, [1]);
    assert_eq!(u.parameters[0].name, "thrust.lighthill_beta [b]");
}

#[test]
fn the_estimates_pattern_takes_every_ranged_estimate_of_both_vehicles() {
    let u = resolve(
        "samples = 4\nseed = 1\nsampler = \"lhs\"\n[[parameters]]\nkey = \"*\"\nexclude = [\"drive.trim_deg\"]\n",
    )
    .unwrap();
    assert!(u.dimensions() > 50, "{}", u.dimensions());
    assert!(u.parameters.iter().all(|p| p.key != "drive.trim_deg"));
    assert!(u.parameters.iter().any(|p| p.key == "drive.max_offset_deg"));
    for p in &u.parameters {
        assert_eq!(p.tag, Some(Tag::Estimate), "{}", p.name);
        assert!(p.range.is_some(), "{}", p.name);
    }
    let hull = u
        .parameters
        .iter()
        .filter(|p| p.key.starts_with("hull."))
        .count();
    assert!(hull >= 8, "{hull}");
    assert!(u
        .parameters
        .iter()
        .filter(|p| p.key.starts_with("hull."))
        .all(|p| p.vehicles == [0, 1]));
}

#[test]
fn the_sample_is_seeded_stays_in_range_and_has_the_stated_marginals() {
    let text = "samples = 1024\nseed = 7\n[[parameters]]\nkey = \"hull.*\"\n[[parameters]]\nkey = \"thrust.lighthill_beta\"\ndistribution = \"normal\"\nsd = 0.1\n";
    let u = resolve(text).unwrap();
    let a = u.sample().unwrap();
    assert_eq!(
        a,
        resolve(text).unwrap().sample().unwrap(),
        "same seed, same sample"
    );
    let other = resolve(&text.replace("seed = 7", "seed = 8"))
        .unwrap()
        .sample()
        .unwrap();
    assert_ne!(a.values, other.values);
    for (j, p) in u.parameters.iter().enumerate() {
        let (lo, hi) = p.range.unwrap();
        let col: Vec<f64> = a.values.iter().map(|v| v[j]).collect();
        assert!(col.iter().all(|x| (lo..=hi).contains(x)), "{}", p.name);
        if let Distribution::Uniform { lo, hi } = p.distribution {
            let mean = col.iter().sum::<f64>() / col.len() as f64;
            // A Sobol' sample's mean of a linear function is exact to O(1/n).
            assert_abs_diff_eq!(mean, 0.5 * (lo + hi), epsilon = 2e-3 * (hi - lo));
        }
    }
    // β ~ N(0.5008, 0.1) truncated to [0.5, 1.0]: almost half-normal above 0.5, whose
    // mean is 0.5 + 0.1·√(2/π) ≈ 0.5798 (the mean 0.0008 above the cut shifts it little).
    let j = u.parameters.len() - 1;
    let mean = a.values.iter().map(|v| v[j]).sum::<f64>() / 1024.0;
    assert_abs_diff_eq!(mean, 0.5805, epsilon = 3e-3);
}

#[test]
fn truncated_normal_quantiles_are_those_of_the_normal_inside_the_cut() {
    let q = |u| sample::truncated_normal_quantile(u, 1.0, 2.0, f64::NEG_INFINITY, f64::INFINITY);
    assert_abs_diff_eq!(q(0.5), 1.0, epsilon = 1e-12);
    assert_abs_diff_eq!(q(0.975), 1.0 + 2.0 * 1.959_963_984_540_054, epsilon = 1e-9);
    // Cut at the mean: the median of the upper half-normal is μ + σ Φ⁻¹(0.75).
    let h = sample::truncated_normal_quantile(0.5, 1.0, 2.0, 1.0, f64::INFINITY);
    assert_abs_diff_eq!(h, 1.0 + 2.0 * 0.674_489_750_196_081_7, epsilon = 1e-9);
}

fn write_fit(dir: &Path, keys: &[&str], est: &[f64], se: &[f64], rho: f64) {
    use crate::ident::{FirstEstimate, IdentSummary, ParameterSummary};
    let s = IdentSummary {
        channels: std::collections::BTreeMap::new(),
        condition_jtj: 10.0,
        correlation: vec![vec![1.0, rho], vec![rho, 1.0]],
        cost: 1.0,
        covariance: vec![
            vec![se[0] * se[0], rho * se[0] * se[1]],
            vec![rho * se[0] * se[1], se[1] * se[1]],
        ],
        dof: 100,
        evaluations: 1,
        first_estimate: FirstEstimate::Unavailable {
            unavailable: "test".into(),
        },
        goodness: None,
        iterations: 1,
        kind: "identify".into(),
        parameters: keys
            .iter()
            .zip(est.iter().zip(se))
            .map(|(k, (&e, &s))| ParameterSummary {
                ci95: [e - 2.0 * s, e + 2.0 * s],
                estimate: e,
                headline: "linearised".into(),
                headline_ci95: [e - 2.0 * s, e + 2.0 * s],
                initial: e,
                key: (*k).to_string(),
                resampling_ci95: [f64::NAN; 2],
                resampling_std_err: f64::NAN,
                std_err: s,
            })
            .collect(),
        profiles: vec![],
        reduced_chi2: 1.0,
        resampling: None,
        rows_dropped: 0,
        runs: vec![],
        start_costs: vec![],
        step_check: None,
        study: "t".into(),
        wall_time_s: 0.0,
        warnings: vec![],
    };
    std::fs::create_dir_all(dir).unwrap();
    std::fs::write(dir.join("summary.json"), serde_json::to_string(&s).unwrap()).unwrap();
}

#[test]
fn a_fit_is_sampled_as_its_multivariate_normal() {
    let dir = tempfile::tempdir().unwrap();
    let keys = ["hull.surge_drag_coefficient", "thrust.lighthill_beta"];
    write_fit(
        &dir.path().join("fit"),
        &keys,
        &[0.2, 0.9],
        &[0.003, 0.005],
        -0.8,
    );
    let (t, p) = specs();
    let vehicles = [
        VehicleRef {
            label: "tendon drive",
            spec: &t,
        },
        VehicleRef {
            label: "propeller",
            spec: &p,
        },
    ];
    let f = file("samples = 4096\nseed = 3\n[[fitted]]\nfolder = \"fit\"\n");
    let u = Uncertainty::resolve(&f, dir.path(), &vehicles).unwrap();
    assert_eq!(u.parameters[0].vehicles, [0, 1], "the hull key is shared");
    assert_eq!(u.parameters[1].vehicles, [0]);
    let s = u.sample().unwrap();
    assert_eq!(s.clamped, 0);
    let n = s.values.len() as f64;
    let mean = |j: usize| s.values.iter().map(|v| v[j]).sum::<f64>() / n;
    let (m0, m1) = (mean(0), mean(1));
    assert_abs_diff_eq!(m0, 0.2, epsilon = 1e-4);
    assert_abs_diff_eq!(m1, 0.9, epsilon = 1e-4);
    let cov = |a: usize, b: usize, ma: f64, mb: f64| {
        s.values
            .iter()
            .map(|v| (v[a] - ma) * (v[b] - mb))
            .sum::<f64>()
            / (n - 1.0)
    };
    let (sd0, sd1) = (cov(0, 0, m0, m0).sqrt(), cov(1, 1, m1, m1).sqrt());
    assert_abs_diff_eq!(sd0, 0.003, epsilon = 0.003 * 0.03);
    assert_abs_diff_eq!(sd1, 0.005, epsilon = 0.005 * 0.03);
    assert_abs_diff_eq!(cov(0, 1, m0, m1) / (sd0 * sd1), -0.8, epsilon = 0.02);
    // A missing folder says which file and what to run.
    let f = file("samples = 4\nseed = 3\n[[fitted]]\nfolder = \"nowhere\"\n");
    let e = Uncertainty::resolve(&f, dir.path(), &vehicles).unwrap_err();
    assert!(
        e.contains("uncertainty.fitted[0].folder") && e.contains("summary.json"),
        "{e}"
    );
    assert!(e.contains("run the identification first"), "{e}");
}

#[test]
fn bad_entries_are_one_line_naming_the_entry_key_and_value() {
    let cases = [
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"hull.surge_drag_coeficient\"\n",
            "did you mean `hull.surge_drag_coefficient`",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"hull.surge_drag_coefficient\"\nrange = [0.01, 0.1]\n",
            "leaves the stated range [0.05, 0.25]",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"hull.surge_drag_coefficient\"\nvehicle = \"propeller\"\n",
            "shared by construction",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"thrust.lighthill_beta\"\nvehicle = \"fish\"\n",
            "no vehicle has that label",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"hull.*\"\n[[parameters]]\nkey = \"hull.surge_drag_coefficient\"\n",
            "already uncertain",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"thrust.lighthill_beta\"\ndistribution = \"normal\"\n",
            "needs `sd`",
        ),
        (
            "samples = 0\nseed = 1\n[[parameters]]\nkey = \"hull.*\"\n",
            "`uncertainty.samples = 0`",
        ),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"*\"\nexclude = [\"*\"]\n",
            "matches no real-valued key",
        ),
        ("samples = 4\nseed = 1\n", "names no uncertain parameter"),
        (
            "samples = 4\nseed = 1\n[[parameters]]\nkey = \"nothing.*\"\n",
            "matches no real-valued key",
        ),
    ];
    for (text, want) in cases {
        let e = resolve(text).unwrap_err();
        assert!(e.contains(want), "{text}: {e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
