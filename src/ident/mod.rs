//! Parameter identification: fit model parameters to tank-test runs by simulation-error least
//! squares, with multi-start, bounds, optional Gaussian priors, and an honest uncertainty
//! statement (covariance from the Jacobian, confidence intervals, correlations,
//! identifiability warnings, profile likelihood).
//!
//! The cost is ½ Σ rᵢ², with rᵢ = (model − measured)/σ_channel over every sample of every run
//! and channel used (headings wrapped to ±π), plus (θ − μ)/σ_prior for each prior.
//!
//! **Method.** Starts: the initial design plus a seeded Latin hypercube, evaluated in parallel
//! through the studies' evaluator. The best `refine` starts are polished by a bounded
//! Levenberg–Marquardt (Moré 1978) in unit-box coordinates, the Jacobian by forward
//! differences with the p + 1 simulations of each iteration run in parallel; a parameter on a
//! bound whose descent direction points out of the box is held there for the step (the active
//! set), and a step that leaves the box is projected back onto it. argmin offers Gauss-Newton but neither bounds nor
//! Levenberg–Marquardt, hence our own (small, tested) implementation.
//!
//! **Uncertainty** (as lmfit): s² = 2·cost/(N − p), Cov = s² (JᵀJ)⁻¹ at the optimum in physical
//! units, standard errors √diag, 95 % intervals θ ± t₀.₉₇₅,N−p·SE, correlations. Warnings: a
//! parameter at a bound, |correlation| > 0.95, a near-singular JᵀJ (condition > 10¹⁰), or a
//! standard error larger than the estimate. Profile likelihood for chosen parameters: the
//! others re-fitted on a grid, and the interval where 2Δcost/s² ≤ 3.84.

pub mod data;
mod fit;
pub mod goodness;
pub mod linear;
mod lm;
pub mod model;
pub mod next_test;
pub mod resample;
mod spec;
pub mod steps;
mod summary;
mod uncertainty;

pub use fit::{fit, fit_with, headline, resampling_kind, FitResult, Headline, StartCost};
pub use lm::{levenberg_marquardt, LmResult, ResidualFn};
pub use spec::{ChannelSpec, Identification, IdentifyFile, ParameterSpec};
pub(crate) use summary::nan_as_null;
pub use summary::{ChannelSummary, FirstEstimate, IdentSummary, ParameterSummary, ProfileSummary};
pub use uncertainty::{identifiability_warnings, profile, t975, uncertainty, Profile, Uncertainty};
