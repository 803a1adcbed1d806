//! An identification's results folder: `fit.toml`, `parameters.csv`, `residuals.parquet`
//! (and `.csv`), `correlation.csv`, `summary.json`, and plots of measured vs simulated per run
//! and channel, of the residuals, and of the profiles.

use std::path::Path;

use polars::prelude::*;

use super::compare::{self, Entry, Setup};
use super::doc::{num, sig, Block, Doc};
use super::plots::{render, render_matrix, Figure, Matrix, Series, REFERENCE};
use super::study::f64_column;
use super::table::{write_csv, write_parquet};
use super::{werr, write_doc, ReportError};
use crate::ident::data::Channel;
use crate::ident::{ChannelSummary, FirstEstimate, FitResult, IdentSummary, Identification};
use crate::maneuver::Maneuver;
use crate::study::{write_atomic, StudyError};

fn err(path: &Path, e: impl std::fmt::Display) -> StudyError {
    StudyError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn unit_of(c: Channel) -> (&'static str, f64) {
    match c {
        Channel::U => ("u (m/s)", 1.0),
        Channel::X => ("x (m)", 1.0),
        Channel::Y => ("y (m)", 1.0),
        Channel::Psi => ("ψ (°)", 180.0 / std::f64::consts::PI),
        Channel::R => ("r (rad/s)", 1.0),
        Channel::Servo => ("servo (°)", 180.0 / std::f64::consts::PI),
    }
}

/// Writes the identification's outputs into `dir`.
///
/// # Errors
/// A file that cannot be written, or a fitted vehicle that does not rebuild.
#[allow(clippy::too_many_lines)]
pub fn write_identification(
    dir: &Path,
    id: &Identification,
    fit: &FitResult,
) -> Result<(), StudyError> {
    std::fs::create_dir_all(dir).map_err(|e| err(dir, e))?;
    // The problem at the steps of the estimate (finer than the vehicle file's after a step
    // refinement), so that the residuals and the fitted vehicle are those of the fit.
    let refined;
    let id = match fit.steps {
        Some((f, v)) => {
            refined = id.at_steps(f, v).map_err(|e| err(dir, e))?;
            &refined
        }
        None => id,
    };
    let th = &fit.best.theta;
    let u = &fit.uncertainty;
    let sim = id.simulate(th).map_err(|e| err(dir, e))?;
    // fit.toml
    let cfg = id.vehicle(th).map_err(|e| err(dir, e))?;
    let (fitted, table) = cfg.portable_toml(Some("propeller_table.csv"));
    if let Some(t) = table {
        let dst = dir.join("propeller_table.csv");
        crate::defaults::copy(&t, &dst).map_err(|e| err(&dst, e))?;
    }
    let mut head = format!(
        "# Fitted by identification study `{}`: {}.\n# Headline 95 % intervals:\n",
        id.file.name, fit.goodness.verdict
    );
    for (i, q) in id.file.parameters.iter().enumerate() {
        let h = &fit.headline[i];
        head.push_str(&format!(
            "#   {} = {:.6} in [{:.6}, {:.6}] ({}; linearised ± {:.2e}; initial {})\n",
            q.key, th[i], h.ci95[0], h.ci95[1], h.kind, u.ci95[i], id.initial[i]
        ));
    }
    for w in &fit.warnings {
        head.push_str(&format!("#   warning: {w}\n"));
    }
    write_atomic(&dir.join("fit.toml"), (head + &fitted).as_bytes())?;
    // parameters.csv
    let mut s = String::from(
        "key,estimate,std_err,ci95_low,ci95_high,initial,lower,upper,profile_low,profile_high,resampling_low,resampling_high,headline_low,headline_high,headline\n",
    );
    for (i, q) in id.file.parameters.iter().enumerate() {
        let prof = fit.profiles.iter().find(|p| p.key == q.key);
        let res = fit.resampling.as_ref().map_or([f64::NAN; 2], |r| r.ci95[i]);
        let h = &fit.headline[i];
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            q.key,
            th[i],
            u.std_err[i],
            th[i] - u.ci95[i],
            th[i] + u.ci95[i],
            id.initial[i],
            q.lower,
            q.upper,
            prof.map_or(f64::NAN, |p| p.low),
            prof.map_or(f64::NAN, |p| p.high),
            res[0],
            res[1],
            h.ci95[0],
            h.ci95[1],
            h.kind
        ));
    }
    write_atomic(&dir.join("parameters.csv"), s.as_bytes())?;
    let mut c = String::from("key");
    for q in &id.file.parameters {
        c.push_str(&format!(",{}", q.key));
    }
    c.push('\n');
    for (i, q) in id.file.parameters.iter().enumerate() {
        c.push_str(&q.key);
        for j in 0..id.n_params() {
            c.push_str(&format!(",{:.4}", u.correlation[(i, j)]));
        }
        c.push('\n');
    }
    write_atomic(&dir.join("correlation.csv"), c.as_bytes())?;
    // residuals table and per-channel statistics
    let (mut run_col, mut t_col, mut ch_col, mut meas_col, mut model_col, mut res_col) = (
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
        Vec::new(),
    );
    let mut stats = std::collections::BTreeMap::new();
    for &(ch, sd) in &id.channels {
        let (mut ss, mut n, mut all) = (0.0, 0usize, Vec::new());
        for (run, m) in id.runs.iter().zip(&sim) {
            let (Some(y), Some(f)) = (run.measured.get(&ch), m.get(&ch)) else {
                continue;
            };
            for i in 0..y.len() {
                let r = crate::ident::model::residual(ch, f[i], y[i]);
                ss += r * r;
                n += 1;
                all.push(y[i]);
                run_col.push(run.id.clone());
                t_col.push(run.t_s[i]);
                ch_col.push(ch.name().to_string());
                meas_col.push(y[i]);
                model_col.push(f[i]);
                res_col.push(r / sd);
            }
        }
        if n > 0 {
            let mean = all.iter().sum::<f64>() / n as f64;
            let tot: f64 = all.iter().map(|y| (y - mean).powi(2)).sum();
            stats.insert(
                ch.name().to_string(),
                ChannelSummary {
                    r2: 1.0 - ss / tot,
                    rmse_si: (ss / n as f64).sqrt(),
                    samples: n,
                    sigma_si: sd,
                },
            );
        }
    }
    let nrows = run_col.len();
    let mut df = DataFrame::new(
        nrows,
        vec![
            Column::new("run_id".into(), run_col),
            Column::new("t_s".into(), t_col),
            Column::new("channel".into(), ch_col),
            Column::new("measured_si".into(), meas_col),
            Column::new("model_si".into(), model_col),
            Column::new("residual_over_sigma".into(), res_col),
        ],
    )
    .map_err(|e| err(dir, e))?;
    write_parquet(&mut df, &dir.join("residuals.parquet")).map_err(|e| err(dir, e))?;
    write_csv(&mut df, &dir.join("residuals.csv")).map_err(|e| err(dir, e))?;
    // summary.json
    let summary = IdentSummary::new(id, fit, stats);
    let text = serde_json::to_string_pretty(&summary).map_err(|e| err(dir, e))?;
    write_atomic(&dir.join("summary.json"), (text + "\n").as_bytes())?;
    // The initial vehicle against the fitted one on every manoeuvre, then the report.
    let initial = id.vehicle(&id.initial).map_err(|e| err(dir, e))?;
    let prov = Some(initial.path.clone());
    let mut a = Entry::new("initial", initial);
    a.provenance_file.clone_from(&prov);
    let mut b = Entry::new("fitted", cfg);
    b.provenance_file = prov;
    for (i, q) in id.file.parameters.iter().enumerate() {
        b.notes.insert(
            q.key.clone(),
            format!(
                "fitted by `{}`: {} in [{}, {}] (95 %, {})",
                id.file.name,
                num(th[i], 5),
                num(fit.headline[i].ci95[0], 5),
                num(fit.headline[i].ci95[1], 5),
                fit.headline[i].kind
            ),
        );
    }
    let setup = Setup {
        name: id.file.name.clone(),
        description: format!("initial against fitted vehicle of `{}`", id.file.name),
        maneuvers: Maneuver::ALL.to_vec(),
        seed_reference: false,
    };
    compare::run_tables(&dir.join("comparison"), &setup, &[a, b]).map_err(|e| err(dir, e))?;
    build(dir).map_err(|e| err(dir, e))?;
    Ok(())
}

fn channel_unit(name: &str) -> (String, f64) {
    Channel::ALL.iter().find(|c| c.name() == name).map_or_else(
        || (name.to_string(), 1.0),
        |&c| {
            let (l, k) = unit_of(c);
            (l.to_string(), k)
        },
    )
}

/// Builds `report.html` and `report.md` of a finished identification folder from its stored
/// tables (`summary.json`, `parameters.csv`, `residuals.parquet`, `comparison/`), rendering
/// its figures (fit overlays, residuals, profiles, correlations) beside them.
///
/// # Errors
/// A [`ReportError`] naming the missing or malformed file.
#[allow(clippy::too_many_lines)]
pub fn build(dir: &Path) -> Result<Doc, ReportError> {
    let sum: IdentSummary = super::read_json(&dir.join("summary.json"))?;
    let df = super::read_parquet(&dir.join("residuals.parquet"))?;
    let mut doc = Doc::new(format!("{}: identification", sum.study));
    let runs = &sum.runs;
    doc.push(Block::Para(format!(
        "Bounded Levenberg–Marquardt fit of the model to {} measured run(s) ({}), multi-start; 95 % intervals from s²(JᵀJ)⁻¹ with Student-t quantiles, and profile-likelihood intervals.",
        runs.len(),
        runs.join(", ")
    )));
    doc.push(Block::Table {
        caption: "Fit".into(),
        head: vec!["quantity".into(), "value".into()],
        rows: vec![
            vec!["weighted cost ½Σ(r/σ)²".into(), num(sum.cost, 4)],
            vec![
                "reduced χ² (s²; ≈ 1 when the stated σ are right)".into(),
                num(sum.reduced_chi2, 4),
            ],
            vec!["degrees of freedom".into(), sum.dof.to_string()],
            vec!["condition number of JᵀJ".into(), num(sum.condition_jtj, 3)],
            vec![
                "Levenberg–Marquardt iterations".into(),
                sum.iterations.to_string(),
            ],
            vec!["simulations".into(), sum.evaluations.to_string()],
            vec![
                "rows dropped (--drop-invalid)".into(),
                sum.rows_dropped.to_string(),
            ],
            vec!["wall-clock time (s)".into(), num(sum.wall_time_s, 2)],
        ],
    });
    if let Some(g) = &sum.goodness {
        doc.push(Block::Para(format!("**Verdict: {}.**", g.verdict)));
    }
    // Parameters with their intervals.
    let pc = dir.join("parameters.csv");
    let ptext = std::fs::read_to_string(&pc).map_err(|e| werr(&pc, e))?;
    let mut rows = Vec::new();
    for line in ptext.lines().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        if c.len() < 10 {
            continue;
        }
        let v = |i: usize| {
            c.get(i)
                .and_then(|x| x.parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let pair = |a: usize, b: usize| {
            if v(a).is_finite() || v(b).is_finite() {
                format!("[{}, {}]", num(v(a), 5), num(v(b), 5))
            } else {
                "–".into()
            }
        };
        rows.push(vec![
            format!("`{}`", c[0]),
            num(v(5), 4),
            num(v(1), 5),
            sig(v(2), 2),
            format!("[{}, {}]", num(v(3), 5), num(v(4), 5)),
            pair(8, 9),
            pair(10, 11),
            match c.get(14) {
                Some(kind) => format!("{} ({kind})", pair(12, 13)),
                None => "–".into(),
            },
            format!("[{}, {}]", num(v(6), 4), num(v(7), 4)),
        ]);
    }
    doc.push(Block::Table {
        caption: "Parameters: estimates and 95 % intervals".into(),
        head: [
            "parameter",
            "initial",
            "estimate",
            "standard error",
            "95 % interval (linearised)",
            "95 % interval (profile)",
            "95 % interval (resampling)",
            "headline 95 % interval",
            "bounds",
        ]
        .map(String::from)
        .to_vec(),
        rows,
    });
    doc.push(Block::Para(
        "The headline interval is the widest credible one: the wider of the linearised and profile intervals when the residuals are consistent with the stated noise, and also the resampling interval under misfit (only it includes model error); clipped to the bounds, which the fit never leaves.".into(),
    ));
    if let Some(r) = &sum.resampling {
        doc.push(Block::Para(format!(
            "Resampling interval: {} over {} ({} refits, {} failed, {} simulations); each refit starts from the estimate.",
            match r.method {
                crate::ident::resample::Method::Jackknife => "leave-one-out jackknife, θ̂ ± t₀.₉₇₅,g−1·SE_J,",
                crate::ident::resample::Method::Bootstrap => "bootstrap percentile interval",
                crate::ident::resample::Method::None => "none",
            },
            r.units,
            r.unit_count,
            r.failed,
            r.evaluations
        )));
    }
    if let Some(c) = &sum.step_check {
        let text = match c.levels.last() {
            Some(l) if c.error.is_empty() => format!(
                "Step check: fitted at sim steps {} / {} ms{}; at half of them the estimates would move by {} standard errors (limit {}): {}.",
                num(1e3 * l.dt_fast_s, 4),
                num(1e3 * l.dt_vehicle_s, 4),
                if c.refinements > 0 {
                    format!(" after {} halving(s) by refine_steps", c.refinements)
                } else {
                    String::new()
                },
                l.shift_se
                    .iter()
                    .map(|x| format!("{x:+.2}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                c.limit_se,
                if c.converged {
                    "step-converged"
                } else {
                    "**not step-converged**"
                }
            ),
            _ => format!("Step check not made: {}.", c.error),
        };
        doc.push(Block::Para(text));
    }
    if let Some(g) = &sum.goodness {
        doc.push(Block::Table {
            caption: "Goodness of fit per run channel (normalised residuals; ✗ = a test beyond 3 standard deviations of white noise)".into(),
            head: [
                "run",
                "channel",
                "samples",
                "mean (σ)",
                "mean score √n·mean",
                "lag-1 ρ₁ (limit)",
                "runs-test z",
                "Ljung–Box Q (lags), z",
                "white",
            ]
            .map(String::from)
            .to_vec(),
            rows: g
                .blocks
                .iter()
                .map(|b| {
                    vec![
                        format!("`{}`", b.run),
                        format!("`{}`", b.channel),
                        b.samples.to_string(),
                        format!("{:+.3}", b.mean_sigma),
                        format!("{:+.1}", b.mean_z),
                        format!("{:+.3} (±{:.3})", b.lag1, b.lag1_limit),
                        format!("{:+.2}", b.runs_z),
                        format!("{:.1} ({}), {:+.1}", b.ljung_box_q, b.ljung_box_lags, b.ljung_box_z),
                        if b.fails { "✗" } else { "✓" }.into(),
                    ]
                })
                .collect(),
        });
    }
    if !sum.channels.is_empty() {
        doc.push(Block::Table {
            caption: "Residuals per channel".into(),
            head: [
                "channel",
                "samples",
                "σ stated (SI)",
                "RMSE (SI)",
                "RMSE / σ",
                "R²",
            ]
            .map(String::from)
            .to_vec(),
            rows: sum
                .channels
                .iter()
                .map(|(k, c)| {
                    vec![
                        format!("`{k}`"),
                        num(c.samples as f64, 0),
                        num(c.sigma_si, 4),
                        num(c.rmse_si, 4),
                        num(c.rmse_si / c.sigma_si, 3),
                        num(c.r2, 4),
                    ]
                })
                .collect(),
        });
    }
    if sum.warnings.is_empty() {
        doc.push(Block::Para(
            "No identifiability or goodness-of-fit warnings (bounds, |ρ| > 0.95, ill-conditioning, SE ≥ |θ|; χ²/ν within 1 ± 3√(2/ν); white residuals: |ρ₁| ≤ 3/√n and runs-test |z| ≤ 3 in every run channel).".into(),
        ));
    } else {
        doc.push(Block::Para(
            "Identifiability and goodness-of-fit warnings:".into(),
        ));
        doc.push(Block::List(sum.warnings.clone()));
    }
    if let FirstEstimate::Estimate {
        effective_drag_kg_per_m: k,
        surge_mass_kg_assumed: m,
        thrust_scale_n_s2: s,
        ..
    } = sum.first_estimate
    {
        // A thrust scale stored as `null` (not finite) was never shown.
        if !s.is_nan() {
            doc.push(Block::Para(format!(
                "First estimate (Clarabel, sign-constrained linear least squares on the integral surge equation, m + m_a = {} kg assumed): thrust scale {} N·s², effective drag {} kg/m.",
                num(m, 3), num(s, 4), num(k, 4)
            )));
        }
    }
    doc.push(Block::Heading(2, "Figures".into()));
    let run_col: Vec<String> = df
        .column("run_id")
        .and_then(|c| c.str().cloned())
        .map(|a| a.iter().map(|x| x.unwrap_or("").to_string()).collect())
        .unwrap_or_default();
    let ch_col: Vec<String> = df
        .column("channel")
        .and_then(|c| c.str().cloned())
        .map(|a| a.iter().map(|x| x.unwrap_or("").to_string()).collect())
        .unwrap_or_default();
    let (t, meas, model, res) = (
        f64_column(&df, "t_s"),
        f64_column(&df, "measured_si"),
        f64_column(&df, "model_si"),
        f64_column(&df, "residual_over_sigma"),
    );
    let mut pairs: Vec<(String, String)> = Vec::new();
    for (r, c) in run_col.iter().zip(&ch_col) {
        if !pairs.iter().any(|(a, b)| a == r && b == c) {
            pairs.push((r.clone(), c.clone()));
        }
    }
    let e = |x: String| werr(dir, x);
    for (r, c) in &pairs {
        let rows: Vec<usize> = (0..df.height())
            .filter(|&i| run_col[i] == *r && ch_col[i] == *c)
            .collect();
        let (label, k) = channel_unit(c);
        let tx: Vec<f64> = rows.iter().map(|&i| t[i]).collect();
        let ym: Vec<f64> = rows.iter().map(|&i| meas[i] * k).collect();
        let yf: Vec<f64> = rows.iter().map(|&i| model[i] * k).collect();
        let yr: Vec<f64> = rows.iter().map(|&i| res[i]).collect();
        let stem = format!("fit_{}_{c}", r.replace(['.', ' '], "_"));
        let svg = render(
            &Figure {
                title: &format!("{r}: {label}"),
                x_label: "t (s)",
                y_label: &label,
                series: vec![
                    Series {
                        label: "measured",
                        x: &tx,
                        y: &ym,
                        dashed: false,
                        markers: true,
                        color: Some(0),
                        ..Default::default()
                    },
                    Series {
                        label: "fitted model",
                        x: &tx,
                        y: &yf,
                        dashed: false,
                        markers: false,
                        color: Some(1),
                        ..Default::default()
                    },
                ],
                equal_aspect: false,
                ..Default::default()
            },
            dir,
            &stem,
        )
        .map_err(e)?;
        doc.push(Block::Figure {
            stem,
            svg,
            caption: format!("Run `{r}`: measured `{c}` and the fitted model."),
        });
        let stem = format!("residual_{}_{c}", r.replace(['.', ' '], "_"));
        let svg = render(
            &Figure {
                title: &format!("{r}: residual of {c} in stated σ"),
                x_label: "t (s)",
                y_label: "residual / σ  ((model − measured) / σ, dimensionless)",
                series: vec![Series {
                    label: "",
                    x: &tx,
                    y: &yr,
                    dashed: false,
                    markers: true,
                    color: Some(0),
                    ..Default::default()
                }],
                equal_aspect: false,
                ..Default::default()
            },
            dir,
            &stem,
        )
        .map_err(e)?;
        doc.push(Block::Figure { stem, svg, caption: format!("Run `{r}`: residuals of `{c}` in units of the stated σ (white noise within ±2 when the model fits).") });
    }
    // Correlation matrix and profiles from summary.json.
    let labels: Vec<String> = sum.parameters.iter().map(|p| p.key.clone()).collect();
    let corr = &sum.correlation;
    if !labels.is_empty() && corr.len() == labels.len() {
        let svg = render_matrix(
            &Matrix {
                title: "parameter correlations",
                rows: &labels,
                cols: &labels,
                values: corr,
                scale_label: "correlation ρ",
            },
            dir,
            "correlation",
        )
        .map_err(e)?;
        doc.push(Block::Figure { stem: "correlation".into(), svg, caption: "Correlations of the estimates (from s²(JᵀJ)⁻¹): |ρ| > 0.95 means the data constrain a combination, not each parameter.".into() });
    }
    for p in &sum.profiles {
        let (key, grid, d) = (&p.key, &p.grid, &p.delta_chi2);
        let limit = vec![3.84; grid.len()];
        let stem = format!("profile_{}", key.replace('.', "_"));
        let svg = render(
            &Figure {
                title: &format!("profile likelihood: {key}"),
                x_label: key,
                y_label: "Δχ² (others re-fitted)",
                series: vec![
                    Series {
                        label: "profile",
                        x: grid,
                        y: d,
                        dashed: false,
                        markers: false,
                        color: Some(0),
                        ..Default::default()
                    },
                    Series {
                        label: "95 % (3.84)",
                        x: grid,
                        y: &limit,
                        dashed: true,
                        markers: false,
                        color: Some(REFERENCE),
                        ..Default::default()
                    },
                ],
                equal_aspect: false,
                ..Default::default()
            },
            dir,
            &stem,
        )
        .map_err(e)?;
        doc.push(Block::Figure { stem, svg, caption: format!("Profile of `{key}`: where the curve crosses 3.84 bounds the 95 % profile interval.") });
    }
    compare::embed(
        dir,
        "Initial against fitted vehicle, every manoeuvre",
        &mut doc,
    )?;
    doc.push(Block::Heading(2, "Files".into()));
    doc.push(Block::List(vec![
        "`fit.toml`: the fitted vehicle file; `parameters.csv`: estimates, errors, intervals; `correlation.csv`".into(),
        "`residuals.parquet` / `.csv`: measured, model and normalised residual per sample; `summary.json`: the fit's statistics".into(),
        "`comparison/`: initial and fitted vehicle through every manoeuvre; `robosalmon report` on this folder rebuilds this report".into(),
    ]));
    write_doc(dir, &doc)?;
    Ok(doc)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_summary_without_a_field_is_a_one_line_error_naming_the_file() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(
            dir.path().join("summary.json"),
            "{\"kind\": \"identify\", \"study\": \"fit\"}\n",
        )
        .unwrap();
        let e = super::build(dir.path()).unwrap_err().to_string();
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.contains("summary.json") && e.contains("missing field `channels`"),
            "{e}"
        );
    }
}
