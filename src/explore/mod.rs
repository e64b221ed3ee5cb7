//! Exploration: sweep grids over any parameters, run chunk by chunk on either backend, and the
//! boundary searches that refine them with extra batched runs, and the study pipeline that ties a
//! sweep to its analyses (`study`).

pub mod boundaries;
pub mod calibrate;
pub mod claims;
pub mod limits;
pub mod reproduce;
pub mod run;
pub mod study;
pub mod sweep;
