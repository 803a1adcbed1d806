//! Scale-out under MPI (`--features mpi`; rsmpi over Open MPI): rank 0 runs the optimiser,
//! the journal and the cache; every other rank evaluates designs on its own rayon pool.
//!
//! - **Same results.** A worker evaluates the same [`Problem`] (each rank loads the same study
//!   file) on the points rank 0 sends, and returns the metrics bit for bit (floats travel as
//!   their IEEE bits); rank 0 scores, caches and journals them exactly as the local evaluator
//!   does, so the evaluations table and the best design equal a single-process run's.
//! - **Dynamic hand-out.** Each worker holds up to one point more than it has threads (the
//!   extra one waits there, so a thread that finishes starts the next without a round trip); a
//!   new point goes to whichever worker returns a result first, so a slow evaluation delays
//!   only itself, not the batch.
//! - **Faults.** Rank 0 journals each result as it arrives; when a rank dies, `mpirun` (or
//!   `srun`) ends the job, and `--resume` (with any number of ranks, or none) replays the
//!   journal.
//!
//! Protocol (tags): a worker sends `HELLO` with its thread count when it is ready; rank 0 sends
//! `TASK` (a point and its position in the batch) and, at the end of a study, `STOP`; the
//! worker answers each task with `RESULT`. Messages are small JSON documents. Both sides poll
//! with short sleeps instead of blocking in MPI, so an idle rank does not spin on a core that
//! an evaluating rank needs (ranks are often oversubscribed on a workstation).

use std::collections::VecDeque;
use std::time::{Duration, Instant};

use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::{Destination, Source};
use serde::{Deserialize, Serialize};

use super::{EvalError, Farm, FarmResult, Problem};
use crate::optim::Point;

const HELLO: i32 = 1;
const TASK: i32 = 2;
const RESULT: i32 = 3;
const STOP: i32 = 4;

/// The first and the longest sleep of an idle rank between polls: the sleep doubles while
/// nothing arrives and starts again at the first after any message. The longest sleep bounds
/// the latency at the end of each batch (an optimiser waits for its whole batch): 1 ms cost
/// 0.36 ms per evaluation with 12-point batches, 100 µs costs 0.1 ms (docs/cluster.md).
const POLL_MIN: Duration = Duration::from_micros(10);
const POLL_MAX: Duration = Duration::from_micros(100);

/// Exponential back-off between polls.
struct Backoff(Duration);

impl Backoff {
    fn new() -> Self {
        Self(POLL_MIN)
    }
    fn reset(&mut self) {
        self.0 = POLL_MIN;
    }
    /// The next sleep.
    fn next(&mut self) -> Duration {
        let d = self.0;
        self.0 = (self.0 * 2).min(POLL_MAX);
        d
    }
}

#[derive(Serialize, Deserialize)]
struct Task {
    j: usize,
    unit: Vec<u64>,
    level: Vec<usize>,
}

#[derive(Serialize, Deserialize)]
struct Answer {
    j: usize,
    metrics: Vec<u64>,
    failure: Option<super::EvalFailure>,
    wall_s: u64,
}

fn transport(e: impl std::fmt::Display) -> EvalError {
    EvalError::Journal(format!("MPI: {e}"))
}

/// The MPI job this process is part of, when it was started by `mpirun`/`srun` with more than
/// one rank.
pub struct Cluster {
    _universe: mpi::environment::Universe,
    world: SimpleCommunicator,
}

impl std::fmt::Debug for Cluster {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Cluster(rank {} of {})", self.rank(), self.size())
    }
}

impl Cluster {
    /// Joins the MPI job, or `None` when not launched by MPI or alone in it.
    ///
    /// # Errors
    /// MPI was launched but cannot be initialised.
    pub fn from_env() -> Result<Option<Self>, EvalError> {
        if super::launched_ranks() < 2 {
            return Ok(None);
        }
        let universe = mpi::initialize().ok_or_else(|| transport("MPI_Init failed"))?;
        let world = universe.world();
        if world.size() < 2 {
            return Ok(None);
        }
        Ok(Some(Self {
            _universe: universe,
            world,
        }))
    }

    /// This process's rank in the MPI job (0 is the coordinator).
    #[must_use]
    pub fn rank(&self) -> usize {
        usize::try_from(self.world.rank()).unwrap_or(0)
    }

    /// Ranks in the job.
    #[must_use]
    pub fn size(&self) -> usize {
        usize::try_from(self.world.size()).unwrap_or(1)
    }

    /// Rank 0 runs the study; the others evaluate.
    #[must_use]
    pub fn is_coordinator(&self) -> bool {
        self.rank() == 0
    }

    /// Threads a worker uses when not told: `SLURM_CPUS_PER_TASK` where set, else this node's
    /// cores shared among the worker ranks on it (`OMPI_COMM_WORLD_LOCAL_SIZE`; on a single
    /// node rank 0, which mostly waits, does not count).
    #[must_use]
    pub fn default_worker_threads() -> usize {
        let var = |v: &str| std::env::var(v).ok().and_then(|s| s.parse::<usize>().ok());
        if let Some(n) = var("SLURM_CPUS_PER_TASK") {
            return n.max(1);
        }
        let cores = std::thread::available_parallelism().map_or(1, std::num::NonZero::get);
        let local = var("OMPI_COMM_WORLD_LOCAL_SIZE").unwrap_or(1).max(1);
        let workers = if var("OMPI_COMM_WORLD_SIZE") == Some(local) {
            local.saturating_sub(1).max(1)
        } else {
            local
        };
        (cores / workers).max(1)
    }

    /// On rank 0: waits for every worker's `HELLO` and returns the farm of them.
    ///
    /// # Errors
    /// A malformed greeting.
    pub fn farm(&self) -> Result<MpiFarm<'_>, EvalError> {
        let mut threads = vec![0usize; self.size()];
        for _ in 1..self.size() {
            let (msg, status) = self.world.any_process().receive_vec_with_tag::<u8>(HELLO);
            let n: usize = serde_json::from_slice(&msg).map_err(transport)?;
            let r = usize::try_from(status.source_rank()).map_err(transport)?;
            threads[r] = n.max(1);
        }
        Ok(MpiFarm {
            world: &self.world,
            threads,
        })
    }

    /// On a worker rank: evaluates what rank 0 sends, on `threads` threads, until it says stop.
    ///
    /// # Errors
    /// The thread pool cannot be built, or a malformed message.
    pub fn serve<P: Problem>(
        &self,
        problem: &P,
        threads: usize,
        time_limit_s: Option<f64>,
    ) -> Result<(), EvalError> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(transport)?;
        let root = self.world.process_at_rank(0);
        let hello = serde_json::to_vec(&threads).map_err(transport)?;
        root.send_with_tag(&hello[..], HELLO);
        let (tx, rx) = std::sync::mpsc::channel::<Answer>();
        let mut outstanding = 0usize;
        let mut wait = Backoff::new();
        pool.in_place_scope(|scope| -> Result<(), EvalError> {
            loop {
                let mut busy = false;
                while let Ok(a) = rx.try_recv() {
                    let msg = serde_json::to_vec(&a).map_err(transport)?;
                    root.send_with_tag(&msg[..], RESULT);
                    outstanding -= 1;
                    busy = true;
                }
                // Every thread busy and the next point already here: nothing can arrive
                // before a result goes back, so wait for one without polling.
                if outstanding > threads {
                    if let Ok(a) = rx.recv() {
                        let msg = serde_json::to_vec(&a).map_err(transport)?;
                        root.send_with_tag(&msg[..], RESULT);
                        outstanding -= 1;
                    }
                    continue;
                }
                if let Some(status) = root.immediate_probe() {
                    busy = true;
                    match status.tag() {
                        TASK => {
                            let (msg, _) = root.receive_vec_with_tag::<u8>(TASK);
                            let t: Task = serde_json::from_slice(&msg).map_err(transport)?;
                            let point = Point {
                                unit: t.unit.into_iter().map(f64::from_bits).collect(),
                                level: t.level,
                            };
                            let tx = tx.clone();
                            outstanding += 1;
                            scope.spawn(move |_| {
                                let t0 = Instant::now();
                                let r = problem.evaluate(
                                    &point,
                                    time_limit_s.map(crate::sim::Deadline::after),
                                );
                                let wall_s = t0.elapsed().as_secs_f64().to_bits();
                                let a = match r {
                                    Ok(m) => Answer {
                                        j: t.j,
                                        metrics: m.into_iter().map(f64::to_bits).collect(),
                                        failure: None,
                                        wall_s,
                                    },
                                    Err(f) => Answer {
                                        j: t.j,
                                        metrics: Vec::new(),
                                        failure: Some(f),
                                        wall_s,
                                    },
                                };
                                let _ = tx.send(a);
                            });
                        }
                        STOP => {
                            let _ = root.receive_vec_with_tag::<u8>(STOP);
                            // Rank 0 stops only after every answer it waited for.
                            return Ok(());
                        }
                        other => return Err(transport(format!("unexpected message tag {other}"))),
                    }
                }
                if busy {
                    wait.reset();
                } else if outstanding > 0 {
                    if let Ok(a) = rx.recv_timeout(wait.next()) {
                        let msg = serde_json::to_vec(&a).map_err(transport)?;
                        root.send_with_tag(&msg[..], RESULT);
                        outstanding -= 1;
                        wait.reset();
                    }
                } else {
                    std::thread::sleep(wait.next());
                }
            }
        })
    }
}

/// The worker ranks seen from rank 0.
pub struct MpiFarm<'c> {
    world: &'c SimpleCommunicator,
    /// Threads of each rank (index = rank; 0 for rank 0, which does not evaluate).
    threads: Vec<usize>,
}

impl MpiFarm<'_> {
    fn send_task(&self, rank: usize, j: usize, p: &Point) -> Result<(), EvalError> {
        let t = Task {
            j,
            unit: p.unit.iter().map(|x| x.to_bits()).collect(),
            level: p.level.clone(),
        };
        let msg = serde_json::to_vec(&t).map_err(transport)?;
        let r = i32::try_from(rank).map_err(transport)?;
        self.world.process_at_rank(r).send_with_tag(&msg[..], TASK);
        Ok(())
    }
}

impl Farm for MpiFarm<'_> {
    fn evaluate(
        &self,
        points: &[(usize, &Point)],
        done: &mut dyn FnMut(FarmResult) -> Result<(), EvalError>,
    ) -> Result<(), EvalError> {
        let mut queue: VecDeque<&(usize, &Point)> = points.iter().collect();
        let mut inflight = vec![0usize; self.threads.len()];
        // Fill every worker up to its thread count, round robin so a short batch spreads out.
        let mut filled = true;
        while filled {
            filled = false;
            for (r, (held, &n)) in inflight.iter_mut().zip(&self.threads).enumerate().skip(1) {
                // One point beyond the worker's threads waits there, so a thread that
                // finishes starts the next point without a round trip.
                if *held < n + 1 {
                    if let Some(&&(j, p)) = queue.front() {
                        queue.pop_front();
                        self.send_task(r, j, p)?;
                        *held += 1;
                        filled = true;
                    }
                }
            }
        }
        let mut received = 0;
        let mut wait = Backoff::new();
        while received < points.len() {
            let Some(status) = self.world.any_process().immediate_probe_with_tag(RESULT) else {
                std::thread::sleep(wait.next());
                continue;
            };
            wait.reset();
            let r = status.source_rank();
            let (msg, _) = self
                .world
                .process_at_rank(r)
                .receive_vec_with_tag::<u8>(RESULT);
            let a: Answer = serde_json::from_slice(&msg).map_err(transport)?;
            let r = usize::try_from(r).map_err(transport)?;
            inflight[r] = inflight[r].saturating_sub(1);
            received += 1;
            if let Some(&(j, p)) = queue.pop_front() {
                self.send_task(r, j, p)?;
                inflight[r] += 1;
            }
            let result = match a.failure {
                None => Ok(a.metrics.into_iter().map(f64::from_bits).collect()),
                Some(f) => Err(f),
            };
            done((a.j, result, f64::from_bits(a.wall_s)))?;
        }
        Ok(())
    }

    fn threads(&self) -> usize {
        self.threads.iter().sum()
    }
}

impl Drop for MpiFarm<'_> {
    /// Tells every worker the study is over.
    fn drop(&mut self) {
        for r in 1..self.threads.len() {
            if let Ok(r) = i32::try_from(r) {
                self.world
                    .process_at_rank(r)
                    .send_with_tag(&[0u8][..], STOP);
            }
        }
    }
}
