//! Optimisers and samplers in ask/tell form ([`types::Optimiser`]).
//!
//! argmin's Nelder-Mead and particle swarm run behind an ask/tell adapter ([`argmin_adapter`]);
//! differential evolution, NSGA-II (with the Pareto utilities of [`pareto`]) and the
//! design-of-experiments samplers are our own.

pub mod types;

pub use types::{rng_from, Continuous, OptimError, Optimiser, Outcome, Point, Space, StudyRng};

pub mod argmin_adapter;
pub mod de;
pub mod doe;
pub mod enumerate;
pub mod nsga2;
pub mod pareto;
