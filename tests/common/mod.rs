pub mod bad_inputs;
pub mod data;
pub mod run;
