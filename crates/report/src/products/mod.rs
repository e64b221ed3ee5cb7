//! The products of each command: the `registry` of every product a results folder may hold
//! (its file and what it holds), and each command's writers, which name a product, never a
//! file name.

pub mod calibration_files;
pub mod decision_files;
pub mod eval_products;
pub mod params_table;
pub mod records_writer;
pub mod refine_files;
pub mod refine_products;
pub mod registry;
pub mod reproduction;
pub mod run_files;
pub mod sweep_files;
pub mod sweep_products;
pub mod table;
