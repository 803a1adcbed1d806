//! `robosalmon run` on a "which tank test next" file (`kind = "next_test"`): rank the
//! candidate tests of a finished identification, check the best by a synthetic refit, write
//! the outputs and print the ranking.

use std::path::{Path, PathBuf};

use robosalmon::display::{significant, value, Table};
use robosalmon::ident::next_test::{check, predict, NextTest};

use super::claim;

/// Runs the study at `path` into `out` (default: the file's `out`, else `reports/<name>`) on
/// `jobs` threads (0: all cores; the result does not depend on it).
pub fn next_test(
    path: &Path,
    out: Option<PathBuf>,
    jobs: usize,
    existing: robosalmon::outdir::Existing,
) -> anyhow::Result<()> {
    let nt = NextTest::load(path)?;
    let mut output = claim(out, nt.out(), "next_test", &nt.input_files(), existing)?;
    let out = output.dir().to_path_buf();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(jobs).build()?;
    let (pred, chk) = pool.install(|| -> anyhow::Result<_> {
        let pred = predict(&nt).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let chk = check(&nt, &pred).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        Ok((pred, chk))
    })?;
    let staging = output.staging()?;
    let sum = robosalmon::report::next_test::write_next_test(&staging, &nt, &pred, &chk)?;
    output.commit()?;
    let mut s = format!(
        "{} (next_test, {}): {} candidates for `{}`, {} simulations in {:.1} s; check refit in {:.1} s\n",
        sum.study,
        nt.file.criterion.name(),
        sum.candidates.len(),
        sum.identification,
        sum.simulations,
        sum.wall_time_s,
        sum.check.wall_time_s
    );
    let mut head = vec!["rank".to_string(), "candidate".into(), "score".into()];
    head.extend(sum.parameters.iter().map(|k| format!("width95 {k}")));
    let mut t = Table::new(head);
    let mut now = vec![String::new(), "(now)".into(), String::new()];
    now.extend(sum.current_width95.iter().map(|w| significant(*w, 3)));
    t.push(now);
    for c in &sum.candidates {
        let mut row = vec![c.rank.to_string(), c.label.clone(), value(c.score)];
        row.extend(c.predicted_width95.iter().map(|w| significant(*w, 3)));
        t.push(row);
    }
    s.push_str(&t.render("  "));
    let c = &sum.check;
    s.push_str(&format!(
        "check of \"{}\" (synthesised, seed {}): predicted → achieved width95\n",
        c.candidate, sum.seed
    ));
    for (i, k) in sum.parameters.iter().enumerate() {
        s.push_str(&format!(
            "  {k}: {} → {}\n",
            significant(c.predicted_width95[i], 3),
            significant(c.achieved_width95[i], 3)
        ));
    }
    s.push_str(&format!("wrote {}\n", out.display()));
    print!("{s}");
    Ok(())
}
