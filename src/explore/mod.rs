//! Exploration: sweep grids over any parameters, run chunk by chunk on either backend, and the
//! boundary searches that refine them with extra batched runs, and the study pipeline that ties a
//! sweep to its analyses (`study`).

#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod boundaries;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod boundaries;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod calibrate;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod calibrate;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod claim_records;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod claim_records;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod claims;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod claims;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod decision;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod decision;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod decision_spec;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod decision_spec;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod horizon;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod horizon;
pub mod identity;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod limits;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod limits;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod margins;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod margins;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod refine;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod refine;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod reproduce;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod reproduce;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod run;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod run;
#[cfg(all(feature = "internals", not(test)))]
#[cfg_attr(test, mutants::skip)]
#[doc(hidden)]
pub mod shard;
#[cfg(any(not(feature = "internals"), test))]
pub(crate) mod shard;

pub mod study;
pub mod sweep;
