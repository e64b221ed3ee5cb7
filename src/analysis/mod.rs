//! Backend-independent analysis of summary records: Pareto fronts and knees, boundary
//! bisection, design across operating conditions (robust fronts).

pub mod boundary;
pub mod pareto;
pub mod robust;
