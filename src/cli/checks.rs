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
    for (threads, wall, eps, whole) in &t.runs {
        s.push_str(&format!(
            "  {threads} thread(s): {eps:8.1} evaluations/s ({wall:.2} s of evaluations, {whole:.2} s with set-up, baseline and summaries)\n"
        ));
    }
    s.push_str(&format!(
        "  parallel efficiency on 2 threads (median rates of the runs above): {:.1} %\n  evaluator overhead beyond the simulation, same designs side by side in batches of ten (1 thread): {:.2} %\n    ({:.3} ms per design through the evaluator, {:.3} ms bare; building a design's vehicle {:.1} µs)\n",
        100.0 * t.efficiency(),
        100.0 * t.overhead(),
        1e3 * t.evaluated_s,
        1e3 * t.bare_s,
        1e6 * t.build_s
    ));
    print!("{s}");
    Ok(())
}
