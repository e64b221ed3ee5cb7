//! Exploration: sweep grids over any parameters, run chunk by chunk on either backend, and the
//! boundary searches that refine them with extra batched runs.

pub mod boundaries;
pub mod calibrate;
pub mod reproduce;
pub mod run;
pub mod sweep;
