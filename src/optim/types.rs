//! The optimisers' common language: a design space of unit-interval and categorical genes, a
//! point in it, the outcome the evaluator returns, and the ask/tell trait every method
//! implements.
//!
//! Optimisers never see physical units, bounds or metric names: the study layer maps a
//! [`Point`] to a vehicle design (linear or log scale, integer levels, catalogue rows) and an
//! evaluation to an [`Outcome`]. That keeps every method testable on analytic functions and
//! lets the evaluator behind `tell` be threads, processes or machines.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// The random-number generator of every method: seeded from the study, stable across
/// platforms and thread counts.
pub type StudyRng = Xoshiro256PlusPlus;

/// A generator seeded from the study seed and a stream label, so that two methods (or two
/// parts of one method) never share a stream.
#[must_use]
pub fn rng_from(seed: u64, stream: u64) -> StudyRng {
    // SplitMix64 of the pair, so nearby seeds give unrelated streams.
    let mut z = seed ^ stream.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    StudyRng::seed_from_u64(z ^ (z >> 31))
}

/// One continuous gene: a value in [0, 1] that the study maps to the variable's range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Continuous {
    /// A real variable.
    Real,
    /// An ordinal integer variable with this many levels (≥ 2); the study maps the unit
    /// value u to level ⌊u·levels⌋ (clamped), and a grid sweep uses the level centres.
    Integer(usize),
}

/// The design space the optimiser works in.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Space {
    /// Continuous genes, in study order.
    pub continuous: Vec<Continuous>,
    /// Categorical genes: number of levels (≥ 1) of each, in study order.
    pub categorical: Vec<usize>,
}

impl Space {
    /// A space of `n` real genes and no categorical ones.
    #[must_use]
    pub fn real(n: usize) -> Self {
        Self {
            continuous: vec![Continuous::Real; n],
            categorical: Vec::new(),
        }
    }

    /// Number of continuous genes.
    #[must_use]
    pub fn n_continuous(&self) -> usize {
        self.continuous.len()
    }
}

/// A point of a [`Space`]: continuous genes in [0, 1] and a level index per categorical gene.
/// Categorical levels are never derived by rounding a continuous value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Point {
    /// Continuous genes in [0, 1].
    pub unit: Vec<f64>,
    /// Level index of each categorical gene.
    pub level: Vec<usize>,
}

impl Point {
    /// A point with continuous genes only.
    #[must_use]
    pub fn continuous(unit: Vec<f64>) -> Self {
        Self {
            unit,
            level: Vec::new(),
        }
    }
}

/// What the evaluator tells the optimiser about one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Objective values, each to be minimised (the study negates maximised metrics and scales
    /// them). Length 1 for single-objective studies.
    pub objectives: Vec<f64>,
    /// Total constraint violation, ≥ 0; 0 when feasible. A failed evaluation scored
    /// `worst` has `f64::INFINITY` here and in `objectives`.
    pub violation: f64,
    /// Scalar for methods that take one number: the weighted objective plus the study's
    /// declared penalty times the violation.
    pub penalised: f64,
}

impl Outcome {
    /// A feasible single-objective outcome.
    #[must_use]
    pub fn scalar(value: f64) -> Self {
        Self {
            objectives: vec![value],
            violation: 0.0,
            penalised: value,
        }
    }

    /// Deb's feasibility rule for single-objective comparison: a feasible outcome beats an
    /// infeasible one, two infeasible ones compare by violation, two feasible ones by the
    /// first objective. `true` when `self` is strictly better than `other`.
    #[must_use]
    pub fn better_than(&self, other: &Outcome) -> bool {
        match (self.violation > 0.0, other.violation > 0.0) {
            (false, true) => true,
            (true, false) => false,
            (true, true) => self.violation < other.violation,
            (false, false) => self.objectives[0] < other.objectives[0],
        }
    }
}

/// Error raised by a method: bad settings for the space, or a misuse of ask/tell.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptimError {
    /// A setting out of range, naming the setting.
    #[error("optimiser.{key} = {value}: {reason}")]
    Setting {
        /// The setting's name under `[optimiser]`, as written in the study file.
        key: &'static str,
        /// The value given for it, as printed.
        value: String,
        /// What is expected.
        reason: String,
    },
    /// A settings table that does not parse (unknown or mistyped setting).
    #[error("optimiser.{key}: {reason}")]
    BadSetting {
        /// The setting named by the parser (or `method`).
        key: String,
        /// Why the table does not parse: `method` missing or unknown, an unknown setting, or
        /// the parser's message.
        reason: String,
    },
    /// The method cannot work on this space (e.g. categorical genes for Nelder-Mead).
    #[error("{method} cannot handle {what}")]
    Unsupported {
        /// Name of the method, as written in the study file's `method`.
        method: &'static str,
        /// What it cannot handle.
        what: String,
    },
    /// `tell` was called with a different number of outcomes than `ask` proposed points.
    #[error("told {told} outcomes for {asked} asked points")]
    Mismatch {
        /// Points proposed by the last `ask`.
        asked: usize,
        /// Outcomes passed to this `tell`.
        told: usize,
    },
    /// The inner solver (e.g. argmin) failed.
    #[error("{0}")]
    Solver(String),
}

/// An optimiser or sampler in ask/tell form.
///
/// The driver calls `ask`, evaluates every proposed point (in any order, on any machine), and
/// calls `tell` with the outcomes in the order of the points. An empty `ask` means the method
/// has finished (converged or sampled everything). A method must be deterministic given its
/// seed and the outcomes it is told: that is what makes resume-by-replay and thread-count
/// independence hold.
pub trait Optimiser: Send {
    /// Method name for reports.
    fn name(&self) -> &'static str;
    /// The next batch of points to evaluate; empty when finished.
    ///
    /// # Errors
    /// An inner solver failure.
    fn ask(&mut self) -> Result<Vec<Point>, OptimError>;
    /// Outcomes of the last batch, in order.
    ///
    /// # Errors
    /// [`OptimError::Mismatch`] when the count differs from the last `ask`.
    fn tell(&mut self, outcomes: &[Outcome]) -> Result<(), OptimError>;
}
