//! Backend-independent analysis of summary records: Pareto fronts and knees, boundary
//! bisection, design across operating conditions (robust fronts), and the decision's scores.

pub mod boundary;
pub mod pareto;
pub mod quadtree;
pub mod robust;
pub mod scores;
