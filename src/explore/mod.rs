//! Exploration: sweep grids over any parameters, run chunk by chunk on either backend, and the
//! boundary searches that refine them with extra batched runs, and the study pipeline that ties a
//! sweep to its analyses (`study`).

#[doc(hidden)]
pub mod boundaries;
#[doc(hidden)]
pub mod calibrate;
#[doc(hidden)]
pub mod claim_records;
#[doc(hidden)]
pub mod claims;
#[doc(hidden)]
pub mod limits;
#[doc(hidden)]
pub mod reproduce;
#[doc(hidden)]
pub mod run;
#[doc(hidden)]
pub mod shard;
pub mod study;
pub mod sweep;
