//! fre-paper: the paper's study on top of the explorer: its claims, the records each is
//! measured from, their reproduction (`fre reproduce`) and the calibration of the parameters the
//! paper leaves open (`fre calibrate`).

pub mod calibrate;
pub mod claim_records;
pub mod claims;
pub mod experiments;
pub mod reproduce;
