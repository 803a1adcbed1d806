//! `robosalmon seed-check`, `robosalmon bench` and `robosalmon report`: the commands that
//! check the model against the Seed, time it, or rebuild a finished folder's report.

use std::path::Path;

/// `robosalmon report DIR`: rebuilds the report of a finished output folder.
pub fn report(dir: &Path) -> anyhow::Result<()> {
    let doc = robosalmon::report::rebuild(dir)?;
    println!(
        "rebuilt {} ({} figures) and report.md",
        dir.join("report.html").display(),
        doc.figures().len()
    );
    Ok(())
}

/// `robosalmon seed-check`: the Seed's numbers and findings beside the model's.
pub fn seed_check() -> anyhow::Result<()> {
    // A finding that does not hold is a result, not an error: the table says so.
    let rows = robosalmon::seed::compare()?;
    print!("{}", robosalmon::seed::markdown(&rows));
    Ok(())
}

/// `robosalmon bench`: the real-time factor of each manoeuvre (median of `repeat` runs) and
/// the study throughput on one and two threads.
pub fn bench(repeat: usize) -> anyhow::Result<()> {
    print!("{}", robosalmon::bench::run(repeat)?);
    let t = robosalmon::bench::throughput(80).map_err(|e| anyhow::anyhow!(e))?;
    let mut s = format!(
        "\nStudy throughput: {} turning circles (150 s, tendon vehicle), Latin hypercube\n",
        t.evaluations
    );
    for r in &t.runs {
        s.push_str(&format!(
            "  {} thread(s): {:8.1} evaluations/s ({:.2} s of evaluations, {:.2} s with set-up, baseline and summaries; CPU time got {:.1} % of {} core(s), other processes used {:.2} cores{})\n",
            r.threads,
            r.rate,
            r.evaluation_wall_s,
            r.wall_s,
            100.0 * r.cpu_fraction,
            r.threads,
            r.other_cores,
            if r.other_cores > 0.1 {
                ": the machine was not quiet"
            } else {
                ""
            }
        ));
    }
    let quiet = t.runs.iter().all(|r| r.other_cores <= 0.1);
    let batches: Vec<String> = t
        .batch_overheads
        .iter()
        .map(|o| format!("{:+.1}", 100.0 * o))
        .collect();
    s.push_str(&format!(
        "  parallel efficiency on 2 threads (median rates of the runs above): {:.1} %{}\n  evaluator overhead beyond the simulation (1 thread): {:.2} % of the simulations inside the evaluated batches; side by side with bare runs of the same designs in batches of ten, median of the batches: {:.2} %\n    (batches: {} %; {:.3} ms per design through the evaluator, {:.3} ms bare; building a design's vehicle {:.1} µs)\n",
        100.0 * t.efficiency(),
        if quiet {
            ""
        } else {
            " (the machine was not quiet during some runs: see above)"
        },
        100.0 * t.direct_overhead,
        100.0 * t.overhead(),
        batches.join(" "),
        1e3 * t.evaluated_s,
        1e3 * t.bare_s,
        1e6 * t.build_s
    ));
    print!("{s}");
    Ok(())
}
