//! Exploration: sweep grids over any parameters, run chunk by chunk on either backend, and the
//! boundary searches that refine them with extra batched runs, and the study pipeline that ties a
//! sweep to its analyses (`study`).

internal! {
    mod boundaries;
    mod calibrate;
    mod claim_records;
    mod claims;
    mod limits;
    mod reproduce;
    mod run;
    mod shard;
}

pub mod study;
pub mod sweep;
