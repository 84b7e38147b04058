pub mod bad_inputs;
