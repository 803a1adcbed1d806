//! `robosalmon run` on an identification file (`kind = "identify"`): fit the vehicle's
//! parameters to tank-test runs, write the outputs and print the estimates.

use std::path::{Path, PathBuf};

use robosalmon::display::{significant, unit, value, Table};

use super::run::RunArgs;
use super::{claim, out_of_range};

/// Runs the identification at `path` into `out` (default: the file's `out`); a worker rank of
/// an MPI job serves the coordinator's simulations instead.
pub fn identify(path: &Path, out: Option<PathBuf>, args: &RunArgs) -> anyhow::Result<()> {
    let id = robosalmon::ident::Identification::load_with(path, args.drop_invalid)?;
    out_of_range(args.strict, &id.baseline.warnings)?;
    let default = PathBuf::from(id.file.out.clone().unwrap_or_default());
    #[cfg(feature = "mpi")]
    let farm = match args.cluster {
        Some(c) if !c.is_coordinator() => {
            let problem = robosalmon::ident::StartCost::new(&id);
            c.serve(&problem, super::run::worker_threads(args.jobs), None)?;
            return Ok(());
        }
        Some(c) => Some(c.farm()?),
        None => None,
    };
    #[cfg(feature = "mpi")]
    let farm_ref = farm.as_ref().map(|f| f as &dyn robosalmon::eval::Farm);
    #[cfg(not(feature = "mpi"))]
    let farm_ref = None;
    let existing = super::existing(false, args.replace)?;
    let mut output = claim(out, default, "identify", &id.input_files(), existing)?;
    let out = output.dir().to_path_buf();
    let fit = robosalmon::ident::fit_with(&id, farm_ref)
        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    #[cfg(feature = "mpi")]
    drop(farm);
    let staging = output.staging()?;
    robosalmon::report::ident::write_identification(&staging, &id, &fit)?;
    output.commit()?;
    let u = &fit.uncertainty;
    let mut s = format!(
        "{} (identify): cost {:.4}, reduced χ² {:.3}, {} LM iterations, {} simulations of {} runs in {:.1} s\n",
        id.file.name,
        fit.best.cost,
        u.s2,
        fit.best.iterations,
        fit.evaluations,
        id.runs.len(),
        fit.wall_s
    );
    if id.dropped > 0 {
        s.push_str(&format!(
            "dropped {} invalid rows (--drop-invalid)\n",
            id.dropped
        ));
    }
    s.push_str(&format!("{}\n", fit.goodness.verdict));
    let mut t = Table::new([
        "parameter",
        "unit",
        "initial",
        "fitted",
        "± (95 %, linearised)",
        "headline 95 % interval",
        "from",
    ]);
    for (i, q) in id.file.parameters.iter().enumerate() {
        let h = &fit.headline[i];
        t.push([
            q.key.clone(),
            unit(&q.key),
            value(id.initial[i]),
            value(fit.best.theta[i]),
            significant(u.ci95[i], 2),
            format!("[{}, {}]", value(h.ci95[0]), value(h.ci95[1])),
            h.kind.clone(),
        ]);
    }
    s.push_str(&t.render("  "));
    let (df, dv) = fit.step_check.steps();
    if let Some(l) = fit.step_check.levels.last() {
        s.push_str(&format!(
            "steps {} / {} ms: at half of them the estimates move by at most {:.2} SE ({}){}\n",
            1e3 * df,
            1e3 * dv,
            l.max_shift_se(),
            if fit.step_check.converged {
                "step-converged"
            } else {
                "NOT step-converged"
            },
            if fit.step_check.refinements > 0 {
                format!(", after {} refinement(s)", fit.step_check.refinements)
            } else {
                String::new()
            }
        ));
    }
    if let Ok(e) = &fit.first_estimate {
        s.push_str(&format!(
            "first estimate (linear surge equation, Clarabel, m + m_a = {:.3} kg): thrust scale {:.3} N·s², effective drag {:.3} kg/m ({} windows)\n",
            e.surge_mass_kg, e.thrust_scale_n_s2, e.drag_kg_per_m, e.windows
        ));
    }
    for w in &fit.warnings {
        s.push_str(&format!("warning: {w}\n"));
    }
    s.push_str(&format!("wrote {}\n", out.display()));
    print!("{s}");
    Ok(())
}
