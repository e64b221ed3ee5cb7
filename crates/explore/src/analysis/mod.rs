//! Backend-independent analysis of summary records: Pareto fronts and knees, boundary
//! bisection, and design across operating conditions (robust fronts). The decision's scores are
//! `decision::scores`.

pub mod boundary;
pub mod pareto;
pub mod quadtree;
pub mod robust;
