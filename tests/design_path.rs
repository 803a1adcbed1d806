//! One design variable followed from the study file, through the evaluator and the results
//! table, back into a vehicle file that reproduces the metrics bit for bit: the typed path
//! (study file → `DesignSpace` → `Assignment` → `VehicleSpec::build` → `evaluations.parquet`)
//! loses nothing on the way.

use crate::common;

use polars::prelude::*;
use robosalmon::config::{Assignment, VehicleConfig, VehicleSpec};
use robosalmon::maneuver::Maneuver;

const STUDY: &str = r#"name = "design_path"
vehicle = "tendon"
budget = 4
seed = 7
set = ["maneuvers.execute_phases=2"]

[[variables]]
key = "tendon.arm_radius_m"
lower = 0.019
upper = 0.026

[[variables]]
name = "offset"
key = "tendon.offset_m"
lower = 0.021
upper = 0.029

[[objectives]]
metric = "turn.steady_turn_radius_m"
goal = "minimise"

[optimiser]
method = "latin_hypercube"
"#;

fn column_f64(df: &DataFrame, name: &str) -> Vec<f64> {
    df.column(name)
        .unwrap_or_else(|e| panic!("column `{name}`: {e}"))
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect()
}

#[test]
fn a_design_variable_goes_from_the_study_file_to_its_parquet_column_and_back_into_a_vehicle_file() {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("design_path.toml");
    std::fs::write(&study, STUDY).unwrap();
    let out = dir.path().join("out");
    common::cli::run_ok(&[
        "run",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let df = ParquetReader::new(std::fs::File::open(out.join("evaluations.parquet")).unwrap())
        .finish()
        .unwrap();
    assert_eq!(df.height(), 4);
    // The column is named by the variable (its key, or the name the file gives).
    let arm = column_f64(&df, "tendon.arm_radius_m");
    let offset = column_f64(&df, "offset");
    let radius = column_f64(&df, "turn.steady_turn_radius_m");
    // The designs span the bounds as a Latin hypercube does: one value per stratum.
    let mut strata: Vec<usize> = arm
        .iter()
        .map(|x| ((x - 0.019) / (0.026 - 0.019) * 4.0).floor() as usize)
        .collect();
    strata.sort_unstable();
    assert_eq!(strata, vec![0, 1, 2, 3], "{arm:?}");

    // Back: the baseline vehicle the study wrote, with each row's values, saved as a vehicle
    // file of its own, loaded again and run, gives the row's metric to the last bit.
    let baseline = VehicleSpec::load(out.join("baseline.toml").to_str().unwrap()).unwrap();
    for row in 0..df.height() {
        let design = [
            Assignment::number(&baseline.key_path("tendon.arm_radius_m").unwrap(), arm[row])
                .unwrap(),
            Assignment::number(&baseline.key_path("tendon.offset_m").unwrap(), offset[row])
                .unwrap(),
        ];
        let file = dir.path().join(format!("row{row}.toml"));
        std::fs::write(&file, baseline.build(&design).unwrap().annotated_toml()).unwrap();
        let cfg = VehicleConfig::load(file.to_str().unwrap(), &[]).unwrap();
        assert_eq!(
            turn_metric(&cfg, "steady_turn_radius_m").to_bits(),
            radius[row].to_bits(),
            "row {row}: the vehicle file does not reproduce the study's metric"
        );
    }
}

/// One turning-circle metric of a vehicle.
fn turn_metric(cfg: &VehicleConfig, name: &str) -> f64 {
    let (m, _) = cfg.run(Maneuver::Turn).unwrap();
    m.list()
        .into_iter()
        .find(|(n, _)| *n == name)
        .map(|(_, v)| v)
        .unwrap()
}
