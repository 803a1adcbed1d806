//! Optimisers and samplers in ask/tell form ([`types::Optimiser`]).
//!
//! argmin's Nelder-Mead and particle swarm run behind an ask/tell adapter ([`argmin_adapter`]);
//! differential evolution, NSGA-II (with the Pareto utilities of [`pareto`]) and the
//! design-of-experiments samplers are our own. The ask/tell bookkeeping they share is in
//! `generation`.

pub mod types;

pub use types::{rng_from, Continuous, OptimError, Optimiser, Outcome, Point, Space, StudyRng};

pub mod argmin_adapter;
pub mod de;
pub mod doe;
pub mod enumerate;
mod generation;
pub mod nsga2;
pub mod pareto;
