//! Every file linkopt writes, from the outcomes of [`crate::app`]: result sets replaced as
//! one unit ([`result_set`]), optimised profiles (CSV, DXF, SVG: [`profile`]), plots
//! ([`plot`]), the files of Pareto fronts, sweeps, simulations and arm runs, and the merge of
//! shard pieces ([`merge`]).

pub mod arm;
pub mod bench;
pub mod console;
pub mod merge;
pub mod multistart;
pub mod pareto;
pub mod plot;
pub mod profile;
pub mod result_set;
pub mod simulate;
pub mod sweep;
