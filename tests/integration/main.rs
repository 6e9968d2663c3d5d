//! Integration tests: one binary, one module per area (ripgrep style).

mod cli;
mod golden;
mod harness;
mod identification;
mod ippdme;
mod kinematics;
mod lab;
mod mechanism;
mod outputs;
mod probe;
mod report;
mod scenarios;
mod sweep;
mod sweep_folders;
mod twin;
mod urdf;
mod viz;
