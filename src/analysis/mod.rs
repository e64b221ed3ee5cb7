//! Backend-independent analysis of summary records: Pareto fronts and knees, boundary
//! bisection.

pub mod boundary;
pub mod pareto;
