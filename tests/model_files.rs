//! The shipped hull and vehicle files: one hull shared by construction, every estimate with a
//! range and a source and inside it, and the range check at work (warnings, `--strict`,
//! calibrations that may not leave a range, overrides of the shared hull).

use crate::common;

use std::path::Path;

use robosalmon::config::VehicleConfig;
use robosalmon::provenance::{self, Tag};

fn data(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("data").join(rel)
}

fn raw(rel: &str) -> toml::Table {
    toml::from_str(&std::fs::read_to_string(data(rel)).unwrap()).unwrap()
}

#[test]
fn both_default_vehicles_include_the_same_hull_and_set_no_hull_value() {
    for v in ["vehicles/tendon.toml", "vehicles/propeller.toml"] {
        let t = raw(v);
        assert_eq!(
            t.get("hull").and_then(toml::Value::as_str),
            Some("../hulls/robosalmon.toml"),
            "{v} must include the shared hull file"
        );
    }
    let (a, b) = (
        VehicleConfig::load("tendon", &[]).unwrap(),
        VehicleConfig::load("propeller", &[]).unwrap(),
    );
    let hull = data("hulls/robosalmon.toml").canonicalize().unwrap();
    for cfg in [&a, &b] {
        assert_eq!(
            cfg.hull_file().map(|p| p.canonicalize().unwrap()),
            Some(hull.clone())
        );
        // Every hull value is annotated in the hull file, none in the vehicle file.
        for ann in cfg
            .annotations()
            .iter()
            .filter(|x| x.key.starts_with("hull."))
        {
            assert_eq!(ann.file.canonicalize().unwrap(), hull, "{}", ann.key);
        }
    }
    // Same hull parameters, bit for bit: the hull is shared by construction.
    let ta: toml::Table = toml::from_str(&a.resolved_toml()).unwrap();
    let tb: toml::Table = toml::from_str(&b.resolved_toml()).unwrap();
    assert_eq!(ta["hull"], tb["hull"]);
}

#[test]
fn every_value_is_tagged_every_estimate_has_a_sourced_range_and_lies_inside_it() {
    for name in [
        "tendon",
        "propeller",
        "remus100_fossen",
        "remus100_prestero",
    ] {
        let cfg = VehicleConfig::load(name, &[]).unwrap();
        assert!(cfg.warnings.is_empty(), "{name}: {:?}", cfg.warnings);
        let tree: toml::Table = toml::from_str(&cfg.resolved_toml()).unwrap();
        // Every number of the resolved vehicle, by key path.
        let mut keys: Vec<String> = robosalmon::config::leaves(&tree)
            .into_iter()
            .filter(|(_, v)| v.is_float() || v.is_integer())
            .map(|(k, _)| k)
            .collect();
        // Step sizes and manoeuvre settings are settings of the run, not of the vehicle.
        keys.retain(|k| !k.starts_with("sim.") && !k.starts_with("maneuvers."));
        assert!(keys.len() > 30, "{name}: {} values", keys.len());
        for k in &keys {
            let a = cfg
                .annotation(k)
                .unwrap_or_else(|| panic!("{name}: `{k}` carries no provenance"));
            assert!(a.tag.is_some(), "{name}: `{k}` has no tag");
            assert!(!a.source.trim().is_empty(), "{name}: `{k}` has no source");
            if a.tag == Some(Tag::Estimate) {
                let (lo, hi) = a
                    .range
                    .unwrap_or_else(|| panic!("{name}: estimate `{k}` has no range"));
                let x = provenance::value_at(&tree, k)
                    .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
                    .unwrap();
                assert!(
                    (lo..=hi).contains(&x),
                    "{name}: `{k}` = {x} outside [{lo}, {hi}]"
                );
                assert!(lo < hi, "{name}: `{k}` has an empty range");
            }
        }
    }
}

#[test]
fn a_value_outside_its_range_warns_and_strict_refuses_it_in_one_line() {
    let cfg = VehicleConfig::load("tendon", &["thrust.lighthill_beta=1.39".into()]).unwrap();
    assert_eq!(cfg.warnings.len(), 1, "{:?}", cfg.warnings);
    assert!(
        cfg.warnings[0]
            .contains("`thrust.lighthill_beta` = 1.39 lies outside its stated range [0.5, 1]"),
        "{}",
        cfg.warnings[0]
    );
    // A hull value names the hull file, where the range is stated.
    let cfg = VehicleConfig::load(
        "propeller",
        &["hull.cross_flow_drag_coefficient=1.2".into()],
    )
    .unwrap();
    assert!(
        cfg.warnings[0].contains("robosalmon.toml:"),
        "{}",
        cfg.warnings[0]
    );

    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let out = common::cli::robosalmon(&[
        "--strict",
        "simulate",
        "--vehicle",
        "tendon",
        "--maneuver",
        "step",
        "--set",
        "thrust.lighthill_beta=1.39",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out_dir.exists(), "nothing is written under --strict");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("--strict") && err.contains("lighthill_beta"),
        "{err}"
    );
}

#[test]
fn the_tail_fin_added_mass_and_the_lighthill_thrust_share_one_beta() {
    use robosalmon::config::Model;
    let load = |beta: f64| {
        let cfg =
            VehicleConfig::load("tendon", &[format!("thrust.lighthill_beta={beta}")]).unwrap();
        let Model::Tendon(v) = cfg.model else {
            unreachable!()
        };
        v
    };
    let (a, b) = (load(0.6), load(0.9));
    // The trailing-edge virtual mass scales with β ...
    approx::assert_relative_eq!(
        b.virtual_mass_kg_per_m / a.virtual_mass_kg_per_m,
        1.5,
        max_relative = 1e-12
    );
    // ... and so does the fin sections' share of the sway added mass: the jointed links keep
    // their own section factor, the hull's Lamb terms do not move.
    let strips = |beta: f64| {
        robosalmon::model::tendon_vehicle::tail_strips(&a.p.tail, beta, -a.p.hull.semi_major_m)
    };
    // The links come first (one strip each), the fin's strips after them.
    let links = a.p.tail.joints;
    let fin = |beta: f64| -> f64 {
        strips(beta)[links..]
            .iter()
            .map(|s| s.added_mass_factor * s.depth_m * s.depth_m * s.length_m)
            .sum()
    };
    let quarter_pi_rho = std::f64::consts::FRAC_PI_4 * 1000.0;
    approx::assert_relative_eq!(
        b.hull.M_a[(1, 1)] - a.hull.M_a[(1, 1)],
        quarter_pi_rho * (fin(0.9) - fin(0.6)),
        max_relative = 1e-9
    );
    assert_eq!(
        strips(0.9).len(),
        links + robosalmon::model::tail::FIN_STRIPS
    );
    assert!(strips(0.9)[..links]
        .iter()
        .all(|s| s.added_mass_factor.to_bits() == a.p.tail.section_added_mass_factor.to_bits()));
}

/// Writes a study file into a fresh temporary folder (kept alive by the returned guard).
fn write_study(body: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("study.toml");
    std::fs::write(&p, body).unwrap();
    (dir, p)
}

const JOINT: &str = r#"name = "joint"
seed = 1
budget = 4
[[vehicles]]
label = "tendon"
file = "tendon"
[[vehicles]]
label = "propeller"
file = "propeller"
"#;

#[test]
fn a_calibration_may_not_leave_a_range_and_bounds_default_to_it() {
    use robosalmon::study::{Study, Variable};
    let target = r#"
[[objectives]]
metric = "tendon.turn.steady_turn_radius_m"
goal = "target"
target = 1.08
[optimiser]
method = "differential_evolution"
population = 4
"#;
    // Bounds beyond the hull's stated cross-flow range [0.55, 1.0]: refused, naming the range.
    let (_d1, p) = write_study(
        &format!(
            "{JOINT}[[variables]]\nkey = \"hull.cross_flow_drag_coefficient\"\nlower = 0.3\nupper = 1.2\n{target}"
        ),
    );
    let e = Study::load(&p).unwrap_err().to_string();
    assert!(e.contains("leave the stated range [0.55, 1]"), "{e}");
    assert!(
        e.contains("a calibration searches only inside the ranges"),
        "{e}"
    );
    // Without bounds the variable searches exactly its range.
    let (_d2, p) = write_study(&format!(
        "{JOINT}[[variables]]\nkey = \"hull.cross_flow_drag_coefficient\"\n{target}"
    ));
    let s = Study::load(&p).unwrap();
    let Variable::Real { lower, upper, .. } = &s.design_space.variables[0] else {
        panic!("expected a real variable")
    };
    approx::assert_relative_eq!(*lower, 0.55);
    approx::assert_relative_eq!(*upper, 1.0);
    // A design study may explore beyond a range, with a warning line.
    let (_d3, p) = write_study(
        &format!(
            "{JOINT}[[variables]]\nkey = \"tendon.arm_radius_m\"\nlower = 0.005\nupper = 0.03\n[[objectives]]\nmetric = \"tendon.turn.steady_turn_radius_m\"\ngoal = \"minimise\"\n[optimiser]\nmethod = \"differential_evolution\"\npopulation = 4\n"
        ),
    );
    let s = Study::load(&p).unwrap();
    assert_eq!(s.warnings.len(), 1, "{:?}", s.warnings);
    assert!(s.warnings[0].contains("vouches for"), "{}", s.warnings[0]);
}

#[test]
fn a_hull_variable_of_a_joint_study_moves_both_vehicles_and_a_scoped_one_only_its_own() {
    use robosalmon::optim::Point;
    use robosalmon::study::Study;
    let (_d, p) = write_study(
        &format!(
            "{JOINT}[[variables]]\nkey = \"hull.cross_flow_drag_coefficient\"\n[[variables]]\nkey = \"drive.max_offset_deg\"\nvehicle = \"tendon\"\n[[variables]]\nkey = \"rudder.area_m2\"\n[[objectives]]\nmetric = \"tendon.turn.steady_turn_radius_m\"\ngoal = \"target\"\ntarget = 1.0\n[optimiser]\nmethod = \"differential_evolution\"\npopulation = 4\n"
        ),
    );
    let s = Study::load(&p).unwrap();
    assert_eq!(s.members.len(), 2);
    assert!(s
        .metric_names
        .iter()
        .any(|m| m == "propeller.turn.steady_turn_radius_m"));
    let point = Point {
        unit: vec![1.0, 0.0, 1.0],
        level: vec![],
    };
    let (t, pr) = (
        s.member_vehicle(0, &point).unwrap(),
        s.member_vehicle(1, &point).unwrap(),
    );
    let value = |c: &VehicleConfig, k: &str| {
        let tree: toml::Table = toml::from_str(&c.resolved_toml()).unwrap();
        provenance::value_at(&tree, k).and_then(toml::Value::as_float)
    };
    let get = |c: &VehicleConfig, k: &str| value(c, k).unwrap();
    // The shared hull moves for both (to the top of its range).
    approx::assert_relative_eq!(get(&t, "hull.cross_flow_drag_coefficient"), 1.0);
    approx::assert_relative_eq!(get(&pr, "hull.cross_flow_drag_coefficient"), 1.0);
    // The scoped offset only for the tendon vehicle; the rudder exists only on the propeller.
    approx::assert_relative_eq!(get(&t, "drive.max_offset_deg"), 15.0);
    assert!(value(&pr, "drive.max_offset_deg").is_none());
    approx::assert_relative_eq!(get(&pr, "rudder.area_m2"), 0.003);
}
