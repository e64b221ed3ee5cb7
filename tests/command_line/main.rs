//! fre end to end, as users run it: the `fre` binary on the shipped scenarios and hostile input,
//! its files, shards and merges, journals, a real Slurm cluster, the peers, the documents'
//! generated sections, and the workspace's shape.
//!
//! One test binary for these suites, so that the workspace is linked once for them all
//! (tests/common is the harness every binary shares).

#[macro_use]
#[path = "../common/mod.rs"]
mod common;

mod bad_input;
mod calibration;
mod decision;
mod eval;
mod explorer;
mod hardening;
mod horizon;
mod output_safety;
mod params;
mod parquet;
mod peers;
mod refine;
mod reproduce;
mod resume;
mod shards;
mod slurm;
mod user_data;
mod workspace;
