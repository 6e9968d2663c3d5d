//! Tests of the metrology module, one file per topic; known answers are derived here from the
//! geometry (point patterns built from their angles, closed-form terms), not from the code
//! under test.

mod iso10360_2;
mod iso10360_5;
mod pretravel_map;
mod qualification;
mod sphere_fit;
mod synth;
