//! The figures of a study's report (convergence, Pareto fronts, parallel coordinates, the DOE
//! scatter plots and the Morris μ*–σ plots) and its sensitivity tables, from the stored
//! evaluations table and `sensitivity.csv`.

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::*;

use super::f64_column;
use crate::report::doc::{num, Block, Doc};
use crate::report::plots::{
    quantity_label, render, render_panels, render_parallel, ColourBar, Figure, Parallel, Series,
    REFERENCE,
};
use crate::report::{werr, ReportError};
use crate::study::summary::StudySummary;

/// Sensitivity rankings by (response, method): (variable, index, secondary index).
type Rankings = BTreeMap<(String, String), Vec<(String, f64, f64)>>;

fn str_column(df: &DataFrame, name: &str) -> Vec<String> {
    df.column(name)
        .and_then(|c| c.cast(&DataType::String))
        .ok()
        .and_then(|c| {
            c.str()
                .ok()
                .map(|a| a.iter().map(|x| x.unwrap_or("").to_string()).collect())
        })
        .unwrap_or_else(|| vec![String::new(); df.height()])
}

fn stem_of(s: &str) -> String {
    s.replace(['.', ' ', '/', ':'], "_")
}

/// Adds the figures and the sensitivity tables of the study summarised by `sum`, whose
/// evaluations table is `df`, to `doc`, rendering the figures into `dir`.
///
/// # Errors
/// A [`ReportError`] naming the figure that could not be drawn or the malformed file.
#[allow(clippy::too_many_lines)]
pub(super) fn add(
    dir: &Path,
    sum: &StudySummary,
    df: &DataFrame,
    doc: &mut Doc,
) -> Result<(), ReportError> {
    let layout = &sum.layout;
    let (variables, objectives, responses) =
        (&layout.variables, &layout.objectives, &layout.responses);
    let (name, kind, method) = (&sum.study, sum.kind.as_str(), sum.method.as_str());
    // Figures from the evaluations table.
    doc.push(Block::Heading(2, "Figures".into()));
    let status = str_column(df, "status");
    let first: Vec<usize> = (0..df.height())
        .filter(|&i| status[i] == "ok" || status[i] == "failed")
        .collect();
    let ok: Vec<usize> = (0..df.height()).filter(|&i| status[i] == "ok").collect();
    let best_flag = f64_column(df, "best");
    let best_row = (0..df.height()).find(|&i| best_flag[i] > 0.5);
    let mut fig =
        |stem: String, svg: String, caption: String| doc.push(Block::Figure { stem, svg, caption });
    let e = |x: String| werr(dir, x);
    if kind != "doe" && method != "nsga2" {
        // Successful evaluations only: a failed one's penalty cost would flatten the rest.
        let index = f64_column(df, "index");
        let cost = f64_column(df, "cost");
        let x: Vec<f64> = ok.iter().map(|&i| index[i] + 1.0).collect();
        let y: Vec<f64> = ok.iter().map(|&i| cost[i]).collect();
        let mut b = f64::INFINITY;
        let running: Vec<f64> = y
            .iter()
            .map(|&c| {
                b = b.min(c);
                b
            })
            .collect();
        let finite = || y.iter().copied().filter(|c| c.is_finite());
        let (lo, hi) = (
            finite().fold(f64::INFINITY, f64::min),
            finite().fold(f64::NEG_INFINITY, f64::max),
        );
        let log_y = lo > 0.0 && hi / lo > 100.0;
        let svg = render(
            &Figure {
                title: &format!("{name}: convergence ({method})"),
                x_label: "evaluation",
                y_label: "cost (weighted, scaled objectives + penalty)",
                series: vec![
                    Series {
                        label: "each successful evaluation",
                        x: &x,
                        y: &y,
                        markers: true,
                        color: Some(0),
                        ..Default::default()
                    },
                    Series {
                        label: "best so far",
                        x: &x,
                        y: &running,
                        color: Some(1),
                        ..Default::default()
                    },
                ],
                log_y,
                ..Default::default()
            },
            dir,
            "convergence",
        )
        .map_err(e)?;
        let failed = first.len() - ok.len();
        fig("convergence".into(), svg, format!("Cost of each successful evaluation (the weighted, scaled objectives plus the constraint penalty) and the best so far{}{}.", if log_y { ", on a logarithmic axis (the costs span more than two decades)" } else { "" }, if failed > 0 { format!("; {failed} failed evaluations (penalty cost) are left out") } else { String::new() }));
    }
    if method == "nsga2" && objectives.len() >= 2 {
        let pareto = f64_column(df, "pareto");
        let m: Vec<String> = objectives.iter().map(|o| o.metric.clone()).collect();
        let labels: Vec<String> = m.iter().map(|x| quantity_label(x)).collect();
        // (x objective, y objective, colouring objective)
        let panels: Vec<(usize, usize, Option<usize>)> = if m.len() >= 3 {
            vec![(0, 1, Some(2)), (0, 2, Some(1)), (1, 2, Some(0))]
        } else {
            vec![(0, 1, None)]
        };
        let front: Vec<usize> = ok.iter().copied().filter(|&i| pareto[i] > 0.5).collect();
        // Designs that violate a constraint are on no front: drawn hollow, apart from the
        // feasible dominated ones.
        let violation = f64_column(df, "violation");
        let (feasible, infeasible): (Vec<usize>, Vec<usize>) = ok
            .iter()
            .partition(|&&i| violation[i].is_nan() || violation[i] <= 0.0);
        let chosen: Vec<usize> = best_row.into_iter().collect();
        let pick = |rows: &[usize], c: &[f64]| rows.iter().map(|&i| c[i]).collect::<Vec<f64>>();
        for (a, b, c) in panels {
            let (ca, cb) = (f64_column(df, &m[a]), f64_column(df, &m[b]));
            let third = c.map(|c| pick(&front, &f64_column(df, &m[c])));
            let (ix, iy) = (pick(&infeasible, &ca), pick(&infeasible, &cb));
            let (ax, ay, fx, fy, bx, by) = (
                pick(&feasible, &ca),
                pick(&feasible, &cb),
                pick(&front, &ca),
                pick(&front, &cb),
                pick(&chosen, &ca),
                pick(&chosen, &cb),
            );
            let colour_bar = third.as_ref().map(|v| {
                let lo = v
                    .iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .fold(f64::INFINITY, f64::min);
                let hi = v
                    .iter()
                    .copied()
                    .filter(|x| x.is_finite())
                    .fold(f64::NEG_INFINITY, f64::max);
                ColourBar {
                    label: c.map_or("", |c| labels[c].as_str()),
                    range: if lo < hi {
                        (lo, hi)
                    } else {
                        (lo - 0.5, lo + 0.5)
                    },
                }
            });
            let stem = if (a, b) == (0, 1) {
                "pareto".to_string()
            } else {
                format!("pareto_{a}_{b}")
            };
            let svg = render(
                &Figure {
                    title: &format!("{name}: Pareto front"),
                    x_label: &labels[a],
                    y_label: &labels[b],
                    series: vec![
                        Series {
                            label: "infeasible (violates a constraint)",
                            x: &ix,
                            y: &iy,
                            markers: true,
                            light: true,
                            color: Some(REFERENCE),
                            ..Default::default()
                        },
                        Series {
                            label: "dominated",
                            x: &ax,
                            y: &ay,
                            markers: true,
                            color: Some(REFERENCE),
                            ..Default::default()
                        },
                        Series {
                            label: "non-dominated",
                            x: &fx,
                            y: &fy,
                            markers: true,
                            color: Some(0),
                            values: third.as_deref(),
                            ..Default::default()
                        },
                        Series {
                            label: "chosen compromise",
                            x: &bx,
                            y: &by,
                            color: Some(1),
                            big: true,
                            ..Default::default()
                        },
                    ],
                    colour_bar,
                    ..Default::default()
                },
                dir,
                &stem,
            )
            .map_err(e)?;
            let colour = c.map_or(String::new(), |c| {
                format!(", coloured by `{}` (scale at the right)", m[c])
            });
            fig(stem, svg, format!("`{}` against `{}` in their own units and signs: every feasible evaluation (grey), the evaluations that violate a constraint (hollow grey), the designs non-dominated over all objectives{colour}, and the chosen compromise (large diamond; nearest the ideal point).", m[b], m[a]));
        }
    }
    // Parallel coordinates over the continuous variables and the objectives (DOE: responses).
    let cont: Vec<String> = variables
        .iter()
        .filter(|v| v.continuous)
        .map(|v| v.name.clone())
        .collect();
    let outs: Vec<String> = if kind == "doe" && !responses.is_empty() {
        responses.clone()
    } else {
        objectives.iter().map(|o| o.metric.clone()).collect()
    };
    if !cont.is_empty() && !outs.is_empty() && ok.len() >= 2 {
        let axes: Vec<String> = cont.iter().chain(&outs).cloned().collect();
        let cols: Vec<Vec<f64>> = axes.iter().map(|a| f64_column(df, a)).collect();
        let rows: Vec<Vec<f64>> = ok
            .iter()
            .map(|&i| cols.iter().map(|c| c[i]).collect())
            .collect();
        let highlight = best_row.and_then(|b| ok.iter().position(|&i| i == b));
        let svg = render_parallel(
            &Parallel {
                title: &format!("{name}: parallel coordinates"),
                axes: &axes,
                rows: &rows,
                colour_by: cont.len(),
                highlight,
            },
            dir,
            "parallel_coordinates",
        )
        .map_err(e)?;
        fig("parallel_coordinates".into(), svg, format!("Every successful evaluation as a line across the variables and {}, each axis scaled to its range (labels: min and max); colour: `{}` (blue low, red high){}.", if kind == "doe" { "responses" } else { "objectives" }, outs[0], if highlight.is_some() { "; black: the chosen design" } else { "" }));
    }
    if kind == "doe" {
        for resp in responses {
            let ys = f64_column(df, resp);
            let yv: Vec<f64> = first.iter().map(|&i| ys[i]).collect();
            let xs: Vec<Vec<f64>> = cont
                .iter()
                .map(|v| {
                    let c = f64_column(df, v);
                    first.iter().map(|&i| c[i]).collect()
                })
                .collect();
            let figs: Vec<Figure<'_>> = cont
                .iter()
                .zip(&xs)
                .map(|(v, x)| Figure {
                    title: v,
                    x_label: v,
                    y_label: resp,
                    series: vec![Series {
                        label: "",
                        x,
                        y: &yv,
                        dashed: false,
                        markers: true,
                        color: Some(0),
                        ..Default::default()
                    }],
                    equal_aspect: false,
                    ..Default::default()
                })
                .collect();
            if figs.is_empty() {
                continue;
            }
            let stem = format!("scatter_{}", stem_of(resp));
            let svg = render_panels(&format!("{resp} against each variable"), &figs, dir, &stem)
                .map_err(e)?;
            fig(
                stem,
                svg,
                format!("`{resp}` of every sampled design against each continuous variable."),
            );
        }
    }
    // Sensitivity.
    let sens = dir.join("sensitivity.csv");
    if sens.is_file() {
        let text = std::fs::read_to_string(&sens).map_err(|x| werr(&sens, x))?;
        let mut by: Rankings = BTreeMap::new();
        for line in text.lines().skip(1) {
            let c: Vec<&str> = line.split(',').collect();
            if c.len() >= 6 {
                by.entry((c[0].to_string(), c[1].to_string()))
                    .or_default()
                    .push((
                        c[3].to_string(),
                        c[4].parse().unwrap_or(f64::NAN),
                        c[5].parse().unwrap_or(f64::NAN),
                    ));
            }
        }
        for ((resp, how), rank) in &by {
            if how == "morris" {
                let pts: Vec<([f64; 1], [f64; 1], &str)> = rank
                    .iter()
                    .map(|(v, m, s)| ([*m], [*s], v.as_str()))
                    .collect();
                let series = pts
                    .iter()
                    .enumerate()
                    .map(|(k, (m, s, v))| Series {
                        label: v,
                        x: m,
                        y: s,
                        dashed: false,
                        markers: true,
                        color: Some(k),
                        ..Default::default()
                    })
                    .collect();
                let stem = format!("morris_{}", stem_of(resp));
                let svg = render(
                    &Figure {
                        title: &format!("Morris screening: {resp}"),
                        x_label: "μ* (mean |elementary effect|, response units per unit range)",
                        y_label: "σ (spread of effects: interaction or non-linearity)",
                        series,
                        equal_aspect: false,
                        ..Default::default()
                    },
                    dir,
                    &stem,
                )
                .map_err(e)?;
                fig(stem, svg, format!("Morris elementary effects of `{resp}`: far right, important; high, interacting or non-linear."));
            }
        }
        doc.push(Block::Heading(2, "Sensitivity".into()));
        for ((resp, how), rank) in &by {
            let (a, b) = if how == "morris" {
                ("μ*", "σ")
            } else {
                (
                    "standardised regression coefficient",
                    "R² of the linear fit",
                )
            };
            doc.push(Block::Table {
                caption: format!("`{resp}` ({how})"),
                head: vec!["rank".into(), "variable".into(), a.into(), b.into()],
                rows: rank
                    .iter()
                    .enumerate()
                    .map(|(k, (v, x, y))| {
                        vec![
                            (k + 1).to_string(),
                            format!("`{v}`"),
                            num(*x, 4),
                            num(*y, 4),
                        ]
                    })
                    .collect(),
            });
        }
    }
    Ok(())
}
