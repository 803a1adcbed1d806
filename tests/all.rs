//! The integration tests, in one binary (`cargo test --release --test all`): one link of the
//! library and its dependencies instead of one per file, and both tiers' tests shared across the
//! test threads. Each module is one file of `tests/`, named by what it checks; `common` holds
//! the helpers they share (the CLI runner, the headless-Chromium check). The MPI tests are a
//! target of their own (`tests/mpi.rs`), built only with the `mpi` feature.

mod common;

mod bad_inputs;
mod browser_check;
mod cli;
mod commands;
mod design_path;
mod fuzz_loaders;
mod hardening;
mod identification;
mod identification_model_error;
mod invariants;
mod keep_results;
mod known_answers;
mod maneuvers;
mod model_files;
mod next_test;
mod optimisers;
mod readme;
mod reports;
mod speed;
mod stability;
mod studies;
mod uncertainty;
mod val_remus100;
