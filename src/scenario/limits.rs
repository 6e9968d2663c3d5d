//! The documented limits of a scenario: every size and every value has a bound, checked by
//! `pcmm check` (and so by every command that loads a scenario), so that no file can make a
//! run exhaust the memory, run for days or overflow.

/// Monte-Carlo repeats (`repeats`, `[sweep] repeats`, `[sweep.quick] repeats`).
pub const MAX_REPEATS: usize = 10_000;
/// Points of a `[sweep]` grid (the product of its axes' lengths), and of its `[sweep.quick]`.
pub const MAX_SWEEP_POINTS: usize = 10_000;
/// Tasks of a sweep: grid points × repeats (each task is one run of the cases).
pub const MAX_SWEEP_TASKS: usize = 1_000_000;
/// Worker threads of `pcmm sweep --jobs` (each thread holds a twin; more than the cores
/// only costs memory and scheduling, and 10⁵ of them ran for minutes on a 0.1 s sweep).
pub const MAX_JOBS: usize = 256;
/// `[[artifact]]` entries.
pub const MAX_ARTIFACTS: usize = 100;
/// `[[case]]` entries.
pub const MAX_CASES: usize = 100;
/// Planned touches of one case (`points_total`, or `points_per_sphere` × its spheres).
pub const MAX_POINTS_PER_CASE: usize = 10_000;
/// `[verification] points`.
pub const MAX_VERIFICATION_POINTS: usize = 1_000_000;
/// Touches simulated and identified in one run: repeats × the planned touches of all cases.
pub const MAX_TOUCHES_PER_RUN: usize = 10_000_000;
/// Verification evaluations in one run: repeats × cases × verification points.
pub const MAX_VERIFICATION_EVALUATIONS: usize = 1_000_000_000;
/// Every length or coordinate in a scenario, in mm (10 m: the machine is well under 1 m).
pub const MAX_LENGTH_MM: f64 = 10_000.0;
/// A `[twin]` backlash or clearance override, µm (10 mm: the URDF's bound for the same values;
/// also the `[sweep]` backlash and clearance axes).
pub const MAX_PLAY_UM: f64 = 10_000.0;
/// A `[twin.zero_offset_error_um]` override, µm (±100 mm: the URDF's bound on a homing error).
pub const MAX_ZERO_OFFSET_UM: f64 = 100_000.0;
/// A probe's lobing amplitude or repeatability σ, µm (`[probe]` and the `[sweep]` axes).
pub const MAX_PROBE_SCATTER_UM: f64 = 1000.0;
/// A force override in `[twin.friction_n]`, N (also the `[sweep]` friction axis and
/// `load_margin_n`).
pub const MAX_FORCE_N: f64 = 10_000.0;
/// `[noise] q_sigma_um` (100 mm).
pub const MAX_Q_SIGMA_UM: f64 = 100_000.0;
/// Characters of a scenario or case name.
pub const MAX_NAME_CHARS: usize = 100;
