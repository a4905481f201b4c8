//! The command line's parts: flags ([`args`]), photon counts and the
//! images they make ([`counts`]), the render command ([`run`]), progress
//! bars ([`progress`]), the JSON report ([`report`]), `compare`
//! ([`compare`]), `merge` ([`merge`]) and `convert` ([`convert`]). Only the binary uses them; the library knows nothing of
//! them.

pub mod args;
pub mod compare;
pub mod convergence;
pub mod convert;
pub mod counts;
pub mod merge;
pub mod progress;
pub mod report;
pub mod run;
