//! Everything fre says in words: a sweep's printed summary, the decision's one rendering,
//! each claim's verdict, the progress bar, and the generated sections of the README and docs.

pub mod claim_text;
pub mod decision_text;
pub mod progress;
pub mod readme;
pub mod readme_results;
pub mod sweep_text;
