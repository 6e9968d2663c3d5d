//! Integration tests: one binary, one module per area (ripgrep style).

mod check;
mod cli;
mod golden;
mod harness;
mod identification;
mod identify_qualification;
mod ippdme;
mod ippdme_rrd;
mod kinematics;
mod lab;
mod lab_lengths;
mod layering;
mod locate;
mod mechanism;
mod outputs;
mod probe;
mod progress;
mod report;
mod scenarios;
mod sweep;
mod sweep_folders;
mod sweep_lab;
mod twin;
mod urdf;
mod viz;
