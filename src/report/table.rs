//! Trajectories as polars tables with unit-suffixed columns, written as CSV and Parquet.

use std::path::Path;

use polars::prelude::*;

use crate::sim::Trajectory;

/// The trajectory as named columns (SI units, unit in the name).
#[must_use]
pub fn trajectory_columns(t: &Trajectory) -> Vec<(&'static str, Vec<f64>)> {
    let col = |f: &dyn Fn(usize) -> f64| (0..t.len()).map(f).collect::<Vec<f64>>();
    vec![
        ("t_s", t.t_s.clone()),
        ("x_m", col(&|i| t.eta[i][0])),
        ("y_m", col(&|i| t.eta[i][1])),
        ("z_m", col(&|i| t.eta[i][2])),
        ("phi_rad", col(&|i| t.eta[i][3])),
        ("theta_rad", col(&|i| t.eta[i][4])),
        ("psi_rad", col(&|i| t.eta[i][5])),
        ("u_m_s", col(&|i| t.nu[i][0])),
        ("v_m_s", col(&|i| t.nu[i][1])),
        ("w_m_s", col(&|i| t.nu[i][2])),
        ("p_rad_s", col(&|i| t.nu[i][3])),
        ("q_rad_s", col(&|i| t.nu[i][4])),
        ("r_rad_s", col(&|i| t.nu[i][5])),
        ("speed_m_s", col(&|i| t.speed_m_s(i))),
        ("servo_cmd_rad", col(&|i| t.channels[i].servo_cmd_rad)),
        ("servo_rad", col(&|i| t.channels[i].servo_rad)),
        ("fin_tip_y_m", col(&|i| t.channels[i].tip_y_m)),
        ("fin_angle_rad", col(&|i| t.channels[i].fin_angle_rad)),
        ("motor_current_a", col(&|i| t.channels[i].current_a)),
        (
            "motor_speed_rad_s",
            col(&|i| t.channels[i].motor_speed_rad_s),
        ),
        ("propulsor_x_n", col(&|i| t.tau[i][0])),
        ("propulsor_y_n", col(&|i| t.tau[i][1])),
        ("propulsor_n_n_m", col(&|i| t.tau[i][5])),
        ("power_w", t.power_w.clone()),
        ("throttle", col(&|i| t.input[i].throttle)),
        ("steer", col(&|i| t.input[i].steer)),
    ]
}

/// Builds the polars frame of a trajectory.
///
/// # Errors
/// Propagates polars errors (none expected: the columns have equal length).
pub fn trajectory_frame(t: &Trajectory) -> PolarsResult<DataFrame> {
    let cols: Vec<Column> = trajectory_columns(t)
        .into_iter()
        .map(|(n, v)| Column::new(n.into(), v))
        .collect();
    DataFrame::new(t.len(), cols)
}

/// Writes `df` as CSV.
///
/// # Errors
/// I/O or polars errors.
pub fn write_csv(df: &mut DataFrame, path: &Path) -> PolarsResult<()> {
    let f = std::fs::File::create(path)?;
    CsvWriter::new(f).finish(df)
}

/// Writes `df` as Parquet.
///
/// # Errors
/// I/O or polars errors.
pub fn write_parquet(df: &mut DataFrame, path: &Path) -> PolarsResult<()> {
    let f = std::fs::File::create(path)?;
    ParquetWriter::new(f).finish(df)?;
    Ok(())
}
