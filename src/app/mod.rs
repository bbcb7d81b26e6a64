//! What each command computes, as typed outcomes: the analysis of a problem's cases
//! ([`analyse`]), an optimisation from one start or many ([`optimise`]), a Pareto front
//! ([`pareto`]), a payload sweep ([`sweep`]), a simulation ([`simulate`]), an arm run
//! ([`arm`]), a gradient check ([`check_gradients`]) and the benchmarks ([`bench`]).
//!
//! Nothing here writes a file or prints: [`crate::output`] turns the outcomes into files
//! and lines. A new command is one file here, its writer one file there.

pub mod analyse;
pub mod arm;
pub mod bench;
pub mod check_gradients;
pub mod coarse_to_fine;
pub mod optimise;
pub mod pareto;
pub mod read;
pub mod simulate;
pub mod sweep;

/// One level of parallelism: the commands that run cases, starts or points in parallel
/// (rayon) keep the small dense products inside each of them sequential (faer), which
/// measured faster than nesting both on two to eight cores.
pub(crate) fn parallel_outer_loop() {
    faer::set_global_parallelism(faer::Par::Seq);
}
