//! `robosalmon bench`: the real-time factor (simulated seconds per wall second) of each
//! manoeuvre of each shipped vehicle, on the calling thread (one core), with the time of one
//! fast sub-step and of one vehicle step. Each row times one simulation (one execute phase);
//! the phase-averaged turn and zig-zag metrics cost `execute_phases` of them (8 by default)
//! on a vehicle with a tail beat.

use std::time::Instant;

use nalgebra::SVector;

use crate::config::{Model, VehicleConfig};
use crate::error::LoadError;
use crate::maneuver::Maneuver;
use crate::math::{rk4_step, Nu};
use crate::model::vehicle::{FastOut, Input, Vehicle};
use crate::sim::{state_rate, SimSettings};

/// One benchmark row.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchRow {
    /// Shipped vehicle timed (`tendon`, `propeller`, `remus100_fossen`, `remus100_prestero`).
    pub vehicle: String,
    /// Manoeuvre timed, with one execute phase.
    pub maneuver: Maneuver,
    /// Simulated time (s).
    pub simulated_s: f64,
    /// Median wall time (s).
    pub wall_s: f64,
    /// Vehicle steps simulated.
    pub vehicle_steps: usize,
}

/// Cost of the two loops of one vehicle, each timed on its own (median of repeats).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepCost {
    /// One fast sub-step (s): servo or motor, tendon and tail or propeller and rudder.
    pub fast_substep_s: f64,
    /// One RK4 step of the hull (four evaluations of the 12-state rate) (s).
    pub hull_step_s: f64,
    /// Fast sub-steps per vehicle step.
    pub substeps: usize,
}

/// Times `fast_step` and the hull's RK4 step of `v` on their own: 4000 sub-steps and 1000
/// hull steps at full throttle and half steer, from a state already swimming, `repeat` times.
fn step_cost<V: Vehicle>(v: &V, sim: &SimSettings, repeat: usize) -> StepCost {
    let substeps = sim.substeps().unwrap_or(1);
    let hf = sim.dt_vehicle_s / substeps as f64;
    let input = Input {
        throttle: 1.0,
        steer: 0.5,
        ..Input::default()
    };
    let nu = Nu::new(0.4, 0.01, 0.0, 0.0, 0.0, 0.1);
    let mut fast = V::Fast::default();
    let mut avg = FastOut::default();
    for k in 0..200 {
        avg = v.fast_step(&mut fast, &input, k as f64 * hf, &nu, hf);
    }
    let (n_fast, n_hull) = (4000, 1000);
    let (mut fast_t, mut hull_t) = (Vec::new(), Vec::new());
    for _ in 0..repeat.max(1) {
        let mut x = fast;
        let t0 = Instant::now();
        for k in 0..n_fast {
            std::hint::black_box(v.fast_step(&mut x, &input, k as f64 * hf, &nu, hf));
        }
        fast_t.push(t0.elapsed().as_secs_f64() / n_fast as f64);
        let mut s = SVector::<f64, 12>::zeros();
        s[6] = 0.4;
        let t0 = Instant::now();
        for _ in 0..n_hull {
            s = rk4_step(&s, sim.dt_vehicle_s, |y| {
                let nu: Nu = y.fixed_rows::<6>(6).into_owned();
                state_rate(v.hull(), y, &v.tau(&nu, &avg))
            });
            s = std::hint::black_box(s);
        }
        hull_t.push(t0.elapsed().as_secs_f64() / n_hull as f64);
    }
    StepCost {
        fast_substep_s: median(&mut fast_t),
        hull_step_s: median(&mut hull_t),
        substeps,
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// The rows of [`measure`] and each vehicle's loop costs.
pub type Measured = (Vec<BenchRow>, Vec<(String, StepCost)>);

/// Times every manoeuvre of each shipped vehicle `repeat` times, and each vehicle's two loops.
///
/// # Errors
/// If a default vehicle file cannot be loaded or a simulation fails.
pub fn measure(repeat: usize) -> Result<Measured, LoadError> {
    let mut rows = Vec::new();
    let mut costs = Vec::new();
    for name in [
        "tendon",
        "propeller",
        "remus100_fossen",
        "remus100_prestero",
    ] {
        let mut cfg = VehicleConfig::load(name, &[])?;
        cfg.maneuvers.execute_phases = 1;
        for m in Maneuver::ALL {
            let mut times = Vec::with_capacity(repeat.max(1));
            let mut simulated = 0.0;
            let mut steps = 0;
            for _ in 0..repeat.max(1) {
                let t0 = Instant::now();
                let r = cfg.run(m);
                times.push(t0.elapsed().as_secs_f64());
                if let Ok((_, traj)) = r {
                    simulated = traj.t_s.last().copied().unwrap_or(0.0);
                    steps = traj.len().saturating_sub(1);
                }
            }
            rows.push(BenchRow {
                vehicle: name.to_string(),
                maneuver: m,
                simulated_s: simulated,
                wall_s: median(&mut times),
                vehicle_steps: steps,
            });
        }
        let cost = match &cfg.model {
            Model::Tendon(v) => step_cost(v.as_ref(), &cfg.sim, repeat),
            Model::Propeller(v) => step_cost(v.as_ref(), &cfg.sim, repeat),
            Model::Auv(v) => step_cost(v.as_ref(), &cfg.sim, repeat),
        };
        costs.push((name.to_string(), cost));
    }
    Ok((rows, costs))
}

/// Runs [`measure`] and formats the tables.
///
/// # Errors
/// As [`measure`].
pub fn run(repeat: usize) -> Result<String, LoadError> {
    let (rows, costs) = measure(repeat)?;
    let mut s = format!(
        "{:<17} {:<8} {:>12} {:>12} {:>16} {:>16}\n",
        "vehicle", "maneuver", "simulated_s", "wall_ms", "real_time_factor", "vehicle_step_us"
    );
    for r in rows {
        s.push_str(&format!(
            "{:<17} {:<8} {:>12.1} {:>12.3} {:>16.0} {:>16.3}\n",
            r.vehicle,
            r.maneuver.name(),
            r.simulated_s,
            1e3 * r.wall_s,
            r.simulated_s / r.wall_s,
            1e6 * r.wall_s / r.vehicle_steps.max(1) as f64
        ));
    }
    s.push_str(&format!(
        "\n{:<17} {:>16} {:>9} {:>16} {:>22}\n",
        "vehicle", "fast_substep_ns", "substeps", "hull_rk4_step_ns", "loops_per_vehicle_step_ns"
    ));
    for (name, c) in costs {
        s.push_str(&format!(
            "{:<17} {:>16.1} {:>9} {:>16.1} {:>22.1}\n",
            name,
            1e9 * c.fast_substep_s,
            c.substeps,
            1e9 * c.hull_step_s,
            1e9 * (c.substeps as f64 * c.fast_substep_s + c.hull_step_s)
        ));
    }
    Ok(s)
}

/// The study used to measure evaluator throughput: the default tendon vehicle's turning
/// circle over a Latin hypercube of tendon geometry.
const THROUGHPUT_STUDY: &str = r#"name = "bench_turning_circle"
vehicle = "tendon"
budget = 0
seed = 1
set = ["maneuvers.turn.duration_s=150"]

[[variables]]
key = "tendon.arm_radius_m"
lower = 0.018
upper = 0.026

[[variables]]
key = "tendon.offset_m"
lower = 0.020
upper = 0.030

[[objectives]]
metric = "turn.steady_turn_radius_m"
goal = "minimise"

[optimiser]
method = "latin_hypercube"
"#;

/// Evaluator throughput of a turning-circle study at 1 and 2 threads, and the evaluator's
/// overhead beyond the bare simulation, measured side by side on the same designs.
#[derive(Debug, Clone, PartialEq)]
pub struct Throughput {
    /// Evaluations per run.
    pub evaluations: usize,
    /// Bare simulation time of one design's manoeuvre (the vehicle already built), mean over
    /// the designs (s).
    pub bare_s: f64,
    /// Time of one design through the evaluator (building the vehicle from the spec and the
    /// design, the simulation, scoring, the cache and the journal), mean over the same
    /// designs, timed alternately with the bare runs (s).
    pub evaluated_s: f64,
    /// Time to build one design's vehicle from the spec and the design, mean (s).
    pub build_s: f64,
    /// (through the evaluator − bare) / bare of each batch of ten designs, in order (–).
    pub batch_overheads: Vec<f64>,
    /// The evaluator's overhead from the evaluated batches alone (–): their wall time beyond
    /// the simulations inside them (the time inside the problem less the vehicles' building),
    /// over those simulations. Free of the noise of timing the simulations twice.
    pub direct_overhead: f64,
    /// Every whole study run, in the order run.
    pub runs: Vec<StudyRun>,
}

/// One whole study run of [`throughput`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyRun {
    /// Threads of the evaluator.
    pub threads: usize,
    /// Wall time of the evaluations (s).
    pub evaluation_wall_s: f64,
    /// Evaluations per second of evaluation wall time.
    pub rate: f64,
    /// Wall time of the whole run with its set-up, baseline and summaries (s).
    pub wall_s: f64,
    /// CPU time the process got over the run (user + system, from `/proc/self/stat`), over
    /// threads × the whole run's wall time (–): below 1 by the evaluator's own idle time, or
    /// because other processes took the cores. NaN where the proc file system is not there.
    pub cpu_fraction: f64,
    /// Cores that other processes (and the hypervisor's steal time) used on average over the
    /// run (from `/proc/stat` less this process): above 0 the machine was not quiet and the
    /// run's rate is not this program's. NaN where the proc file system is not there.
    pub other_cores: f64,
}

/// Busy CPU time of the whole machine so far, every core (s): user, nice, system, irq,
/// softirq and steal of the first line of `/proc/stat` (ticks of 1/100 s); `None` elsewhere.
fn machine_busy_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    let f: Vec<f64> = stat
        .lines()
        .next()?
        .split_whitespace()
        .skip(1)
        .map(|x| x.parse().unwrap_or(0.0))
        .collect();
    // user nice system idle iowait irq softirq steal
    let busy = [0, 1, 2, 5, 6, 7]
        .iter()
        .filter_map(|&i| f.get(i))
        .sum::<f64>();
    Some(busy / 100.0)
}

/// CPU time of this process so far, user + system (s), from `/proc/self/stat` (fields 14
/// and 15, in the kernel's user-visible ticks of 1/100 s on Linux); `None` elsewhere.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is in parentheses and may hold spaces: count after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

impl Throughput {
    /// Median evaluations per second of the runs on `threads` threads.
    #[must_use]
    pub fn rate(&self, threads: usize) -> f64 {
        let mut r: Vec<f64> = self
            .runs
            .iter()
            .filter(|r| r.threads == threads)
            .map(|r| r.rate)
            .collect();
        median(&mut r)
    }

    /// Parallel efficiency on 2 threads: the median 2-thread rate over twice the median
    /// 1-thread rate, from runs taken alternately.
    #[must_use]
    pub fn efficiency(&self) -> f64 {
        self.rate(2) / self.rate(1) / 2.0
    }

    /// Evaluator overhead beyond the simulation: the median over the batches of ten of
    /// (through the evaluator − bare) / bare, on the same designs, one thread (the median,
    /// because a disturbance of the machine during one batch's half swings that batch's
    /// ratio by several per cent either way).
    #[must_use]
    pub fn overhead(&self) -> f64 {
        median(&mut self.batch_overheads.clone())
    }
}

/// Measures study throughput with `evaluations` designs: three rounds of one 1-thread and one
/// 2-thread run, the order alternating from round to round (1, 2 · 2, 1 · 1, 2), so that a
/// disturbance of the machine or a change of its clock during the measurement falls on both
/// thread counts alike; each run's rate is over the wall time of its evaluations (the
/// serial set-up of the output folder, the baseline design evaluated outside the budget and
/// the summaries are timed apart, in the whole-run wall time).
///
/// # Errors
/// The study cannot be built or run.
pub fn throughput(evaluations: usize) -> Result<Throughput, String> {
    use crate::study::{run, NoProgress, RunOptions, Study};
    let dir = std::env::temp_dir().join(format!("robosalmon-bench-{}", std::process::id()));
    let path = dir.join("bench.toml");
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let text = THROUGHPUT_STUDY.replace("budget = 0", &format!("budget = {evaluations}"));
    let study = Study::from_text(&path, &text, None).map_err(|e| e.to_string())?;
    // Side by side on the same designs, in batches of ten as a study's generation asks them,
    // alternating which goes first: the bare simulations of vehicles already built, and the
    // whole evaluator path for the same batch (one journal sync per batch, as in a study).
    let mut opt = crate::study::build_optimiser(&study).map_err(|e| e.to_string())?;
    let pts = opt.ask().map_err(|e| e.to_string())?;
    let problem = crate::study::VehicleProblem::new(&study);
    let journal = crate::eval::Journal::create(&dir.join("overhead.jsonl"), "bench")?;
    let mut ev = crate::eval::Evaluator::new(&problem, study.scoring(), 1)
        .map_err(|e| e.to_string())?
        .with_journal(journal, Vec::new());
    // One untimed run first, so that neither side pays for a cold cache.
    if let Some(p) = pts.first() {
        let _ = study.vehicle(p).map(|c| c.run(Maneuver::Turn));
    }
    let (mut bare_total, mut evaluated_total, mut build_total) = (0.0, 0.0, 0.0);
    let mut batch_overheads = Vec::new();
    for (i, batch) in pts.chunks(10).enumerate() {
        let (bare0, evaluated0) = (bare_total, evaluated_total);
        let t = Instant::now();
        let cfgs = batch
            .iter()
            .map(|p| study.vehicle(p))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| e.to_string())?;
        build_total += t.elapsed().as_secs_f64();
        let mut bare = || {
            let t = Instant::now();
            for cfg in &cfgs {
                let _ = cfg.run(Maneuver::Turn);
            }
            bare_total += t.elapsed().as_secs_f64();
        };
        let mut evaluated = || {
            let t = Instant::now();
            let r = ev.evaluate(batch.to_vec(), &|_| {});
            evaluated_total += t.elapsed().as_secs_f64();
            r.map(|_| ()).map_err(|e| e.to_string())
        };
        if i % 2 == 0 {
            bare();
            evaluated()?;
        } else {
            evaluated()?;
            bare();
        }
        batch_overheads.push((evaluated_total - evaluated0) / (bare_total - bare0) - 1.0);
    }
    let n = pts.len().max(1) as f64;
    let (bare_s, evaluated_s, build_s) = (bare_total / n, evaluated_total / n, build_total / n);
    // The same overhead without a second timing of the simulations: the evaluator's time
    // beyond what its evaluations spent inside the problem (`busy_s`), plus the building of
    // the vehicles that the problem does inside it, over the rest (the simulations).
    let simulations_s = ev.busy_s - build_total;
    let direct_overhead = (evaluated_total - simulations_s) / simulations_s;
    let mut runs = Vec::new();
    for (k, threads) in [1, 2, 2, 1, 1, 2].into_iter().enumerate() {
        let opts = RunOptions {
            threads,
            resume: false,
            farm: None,
        };
        let mut out = crate::outdir::Output::claim(
            &dir.join(format!("out-{k}")),
            "run",
            &study.input_files(),
            crate::outdir::Existing::Replace,
        )
        .map_err(|e| e.to_string())?;
        let (cpu0, machine0) = (process_cpu_s(), machine_busy_s());
        let res = run(&study, &opts, &mut out, &NoProgress).map_err(|e| e.to_string())?;
        let cpu_s = process_cpu_s().zip(cpu0).map_or(f64::NAN, |(b, a)| b - a);
        let machine_s = machine_busy_s()
            .zip(machine0)
            .map_or(f64::NAN, |(b, a)| b - a);
        out.finish().map_err(|e| e.to_string())?;
        let n = res.counts.evaluated;
        let lanes = threads as f64;
        runs.push(StudyRun {
            threads,
            evaluation_wall_s: res.evaluation_wall_s,
            rate: n as f64 / res.evaluation_wall_s,
            wall_s: res.wall_s,
            cpu_fraction: cpu_s / (lanes * res.wall_s),
            other_cores: ((machine_s - cpu_s) / res.wall_s).max(0.0),
        });
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(Throughput {
        evaluations,
        bare_s,
        evaluated_s,
        build_s,
        batch_overheads,
        direct_overhead,
        runs,
    })
}
