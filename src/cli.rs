//! Argument parsing (clap, validation only) and dispatch to the library.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand};
use nalgebra::Vector3;

use pcmm::command;
use pcmm::report::Console;

/// Print to stdout; a closed pipe (`pcmm run … | head`) is not an error worth a panic.
macro_rules! sayln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
use pcmm::kinematics::{self, Params};
use pcmm::scenario;

/// Digital twin and kinematic calibration of a 3-DOF parallel CMM (linear delta).
#[derive(Debug, Parser)]
#[command(version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario: simulate touches, identify every case, verify; print the tables and
    /// write results.json and touches.csv.
    Run(RunArgs),
    /// Validate a scenario file and say what is wrong.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Check in this mode (as `run --mode`): the paper's analytic simulation or the
        /// physics twin.
        #[arg(long, value_enum)]
        mode: Option<ModeArg>,
    },
    /// Kinematics of the virtual link model, in mm.
    Kin {
        #[command(subcommand)]
        command: KinCommand,
    },
    /// Calibrate from measured touches (CSV: sphere,q0_mm,q1_mm,q2_mm[,dir_x,dir_y,dir_z]).
    Identify(IdentifyArgs),
    /// The physics twin (rapier, from the URDF).
    Twin {
        #[command(subcommand)]
        command: TwinCommand,
    },
    /// Run the scenario's [sweep] grid × Monte-Carlo repeats in parallel (resumable; one shard
    /// of it on a cluster) and write sweep.csv, summary.json, summary.md and plots.
    Sweep(SweepArgs),
    /// Join the shard folders of a sweep into the files of an unsharded run.
    Merge(MergeArgs),
    /// Serve the scenario's machine to CMM software over I++ DME (TCP; docs/ippdme.md). The
    /// first line on stdout is the address it listens on.
    Serve(ServeArgs),
}

#[derive(Debug, Args)]
struct ServeArgs {
    /// Scenario file (TOML): its true machine, artifacts and probe.
    scenario: PathBuf,
    /// Address to listen on (port 0: any free port).
    #[arg(long, default_value = "127.0.0.1:1294")]
    listen: String,
    /// A run's results.json: report positions through the model it identified.
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// The case of --calibration to use (default: its first).
    #[arg(long, requires = "calibration")]
    case: Option<String>,
    /// Wall seconds per simulated second of the machine's moves (1: real time; 0: no waiting).
    #[arg(long, default_value_t = 1.0)]
    time_scale: f64,
    /// Log the sessions (moves, probe paths, each PtMeas, errors) to rerun; a recording is
    /// flushed whenever a client leaves.
    #[command(flatten)]
    viz: VizArgs,
}

#[derive(Debug, Args)]
struct SweepArgs {
    /// Scenario file with a [sweep] table.
    scenario: PathBuf,
    /// Output folder (default: out/<scenario name>-sweep, or -quick); a shard writes into
    /// <out>/shard-<K>-of-<N>.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Worker threads, 1 to 256 (default: one per core).
    #[arg(long, value_parser = jobs_in_range)]
    jobs: Option<usize>,
    /// The reduced grid ([sweep.quick]).
    #[arg(long)]
    quick: bool,
    /// Run part K of N of the grid (default: from SLURM_ARRAY_TASK_ID/COUNT, else the whole).
    #[arg(long, value_name = "K/N", conflicts_with = "shards")]
    shard: Option<String>,
    /// Number of shards of a Kubernetes Indexed Job (K from JOB_COMPLETION_INDEX).
    #[arg(long, value_name = "N")]
    shards: Option<usize>,
}

#[derive(Debug, Args)]
struct MergeArgs {
    /// The shard folders (every shard of one sweep).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder (default: the first shard folder's parent).
    #[arg(long)]
    out: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum TwinCommand {
    /// Print the virtual-link model derived from the URDF and the twin's fidelity figures:
    /// (a) all imperfections zero, (b) backlash, (c) clearance, (d) screw preload. Exits 1 when
    /// a check fails.
    Check(TwinCheckArgs),
}

#[derive(Debug, Args)]
struct TwinCheckArgs {
    /// URDF of the machine (default: the scenario's, else urdf/pcmm.urdf).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Scenario whose [twin] overrides to apply: checks (b) and (c) then use its backlash and
    /// clearance where it sets them.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Poses of check (a), spread over the verification volume.
    #[arg(long, default_value_t = 50, value_parser = clap::value_parser!(u16).range(1..))]
    poses: u16,
    /// Poses of checks (b)-(d).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u16).range(1..))]
    check_poses: u16,
    /// Backlash width for check (b) when the machine has none (on axis 0), µm.
    #[arg(long, default_value_t = 10.0)]
    backlash_um: f64,
    /// Clearance for check (c) when the machine has none (radial = axial, every site), µm.
    #[arg(long, default_value_t = 10.0)]
    clearance_um: f64,
    #[command(flatten)]
    viz: VizArgs,
}

#[derive(Debug, Args)]
struct RunArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    /// Output folder (default: out/<scenario name>).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the scenario's mode: the paper's analytic simulation or the physics twin.
    #[arg(long, value_enum)]
    mode: Option<ModeArg>,
    /// Worker threads for the physics runs (the plans and the attribution's runs run in
    /// parallel; the results do not depend on it). Default: one per core.
    #[arg(long, value_parser = jobs_in_range)]
    jobs: Option<usize>,
    #[command(flatten)]
    viz: VizArgs,
}

/// Where the touches come from.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum ModeArg {
    /// The paper's simulation: inverse kinematics of the true machine plus encoder noise.
    Analytic,
    /// The physics twin's probing cycle.
    Physics,
}

impl From<ModeArg> for pcmm::scenario::Mode {
    fn from(m: ModeArg) -> Self {
        match m {
            ModeArg::Analytic => Self::Analytic,
            ModeArg::Physics => Self::Physics,
        }
    }
}

/// Where to send a rerun recording (none of these: nothing is logged).
#[derive(Debug, Args)]
#[group(multiple = false)]
struct VizArgs {
    /// Save a rerun recording to this .rrd file.
    #[arg(long, value_name = "FILE")]
    rrd: Option<PathBuf>,
    /// Start a rerun viewer found on PATH and stream to it.
    #[arg(long)]
    spawn: bool,
    /// Stream to a running rerun viewer at this gRPC URL (e.g. rerun+http://127.0.0.1:9876/proxy).
    #[arg(long, value_name = "URL")]
    connect: Option<String>,
}

impl VizArgs {
    fn target(&self) -> Option<pcmm::viz::Target> {
        if let Some(p) = &self.rrd {
            Some(pcmm::viz::Target::File(p.clone()))
        } else if self.spawn {
            Some(pcmm::viz::Target::Spawn)
        } else {
            self.connect.clone().map(pcmm::viz::Target::Connect)
        }
    }
}

#[derive(Debug, Args)]
struct IdentifyArgs {
    /// Touches file (CSV).
    touches: PathBuf,
    /// Scenario giving the machine, the spheres and the unknowns.
    #[arg(long)]
    scenario: PathBuf,
    /// Case of the scenario whose unknowns to identify (default: the first).
    #[arg(long)]
    case: Option<String>,
    /// Output folder (default: out/<scenario name>-identify).
    #[arg(long)]
    out: Option<PathBuf>,
    /// A lab day's results.json (`pcmm run` of a scenario with [qualification]): use the
    /// stylus it qualified (its effective radius; its map only through a calibrated model)
    /// instead of the nominal ball.
    #[arg(long, value_name = "RESULTS_JSON")]
    qualification: Option<PathBuf>,
    /// The model the stylus was qualified through: `nominal` (the uncalibrated machine, as a
    /// run's first calibration uses it) or a case's name (requalified through its calibration).
    #[arg(long, value_name = "MODEL", requires = "qualification")]
    qualified_through: Option<String>,
}

#[derive(Debug, Subcommand)]
enum KinCommand {
    /// Inverse kinematics: tip X Y Z (mm) → encoder carriage positions q0 q1 q2 (mm).
    #[command(allow_negative_numbers = true)]
    Ik {
        /// Tip x (mm).
        x: f64,
        /// Tip y (mm).
        y: f64,
        /// Tip z (mm).
        z: f64,
        /// Parameter file (TOML: rod_length_mm, carriage_offset_error_mm, probe_length_mm);
        /// default: the nominal design.
        #[arg(long)]
        params: Option<PathBuf>,
    },
    /// Forward kinematics: encoder carriage positions Q0 Q1 Q2 (mm) → tip x y z (mm).
    #[command(allow_negative_numbers = true)]
    Fk {
        /// Carriage 0 (mm).
        q0: f64,
        /// Carriage 1 (mm).
        q1: f64,
        /// Carriage 2 (mm).
        q2: f64,
        /// Parameter file, as for `ik`.
        #[arg(long)]
        params: Option<PathBuf>,
    },
}

fn serve(a: &ServeArgs) -> Result<ExitCode> {
    let req = command::ServeRequest {
        scenario: a.scenario.clone(),
        listen: a.listen.clone(),
        calibration: a.calibration.clone(),
        case: a.case.clone(),
        time_scale: a.time_scale,
        viz: a.viz.target(),
    };
    command::serve(
        &req,
        &mut Console::stdio(),
        std::sync::Arc::new(|m: &str| eprintln!("{m}")),
    )?;
    Ok(ExitCode::SUCCESS)
}

/// Run the parsed command.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run_scenario(&a),
        Command::Check { scenario, mode } => {
            command::check(&scenario, mode.map(Into::into), &mut Console::stdio())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Kin { command } => kin(command),
        Command::Identify(a) => identify(&a),
        Command::Twin {
            command: TwinCommand::Check(a),
        } => twin_check(&a),
        Command::Sweep(a) => sweep(&a),
        Command::Merge(a) => merge(&a),
        Command::Serve(a) => serve(&a),
    }
}

/// Progress of a sweep on stderr: an indicatif bar on a terminal, plain lines otherwise.
struct SweepProgress {
    bar: Option<indicatif::ProgressBar>,
    plain: std::sync::Mutex<(usize, usize, std::time::Instant)>,
}

impl SweepProgress {
    fn new() -> Self {
        use std::io::IsTerminal as _;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:20} {pos}/{len} tasks, {elapsed} elapsed, ETA {eta} — {wide_msg}",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Self {
            bar,
            plain: std::sync::Mutex::new((0, 0, std::time::Instant::now())),
        }
    }
}

impl pcmm::sweep::Progress for SweepProgress {
    fn start(&self, total: usize, done: usize) {
        eprintln!("sweep: {total} tasks (grid point × repeat), {done} already done");
        if let Some(b) = &self.bar {
            b.set_length(total as u64);
            b.set_position(done as u64);
            b.reset_eta();
        }
        let mut p = self
            .plain
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *p = (done, total, std::time::Instant::now());
    }

    fn task_done(&self, point: &pcmm::sweep::GridPoint, repeat: usize) {
        if let Some(b) = &self.bar {
            // The values that tell grid points apart first: the line is cut at the terminal.
            let bl = point.backlash.map(|x| (x * 1e9).round() / 1e3);
            b.set_message(format!(
                "backlash {}/{}/{} µm, {} plan, friction {} N, {} mode, repeat {repeat}",
                bl[0],
                bl[1],
                bl[2],
                point.plan.name(),
                point.friction.map_or_else(|| "URDF".into(), |f| f.to_string()),
                point.mode.name()
            ));
            b.inc(1);
            return;
        }
        let mut p = self
            .plain
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        p.0 += 1;
        let (done, total, t0) = *p;
        // Plain lines: about twenty over the run, and the last.
        if done == total || done % (total / 20).max(1) == 0 {
            eprintln!(
                "sweep: {done}/{total} tasks, {:.1} s — {} #{repeat}",
                t0.elapsed().as_secs_f64(),
                point.key()
            );
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_with_message("done");
        }
    }
}

fn report_outcome(o: &pcmm::sweep::SweepOutcome, wall: f64) {
    sayln!(
        "{}: {} grid points, {} tasks run now, {} found done; {:.2} s wall, {:.2} s in tasks",
        o.dir.display(),
        o.points,
        o.tasks_run,
        o.tasks_skipped,
        wall,
        o.task_wall_s
    );
    for f in &o.outputs {
        sayln!("wrote {}", f.display());
    }
}

/// `--jobs`: a count in 1 ..= `MAX_JOBS`, said with the range when not.
fn jobs_in_range(s: &str) -> std::result::Result<usize, String> {
    let max = pcmm::scenario::limits::MAX_JOBS;
    s.parse::<usize>()
        .ok()
        .filter(|n| (1..=max).contains(n))
        .ok_or_else(|| format!("expected a number of worker threads in 1..={max}, found `{s}`"))
}

fn sweep(a: &SweepArgs) -> Result<ExitCode> {
    let shard = pcmm::sweep::Shard::resolve(a.shard.as_deref(), a.shards, |k| std::env::var(k).ok())
        .map_err(anyhow::Error::msg)?;
    let out = match &a.out {
        Some(o) => o.clone(),
        None => {
            let s = scenario::load_scenario(&a.scenario)?;
            PathBuf::from("out").join(format!("{}-{}", s.name, if a.quick { "quick" } else { "sweep" }))
        }
    };
    let opts = pcmm::sweep::SweepOptions {
        scenario: a.scenario.clone(),
        out,
        jobs: a.jobs,
        quick: a.quick,
        shard,
    };
    let t0 = std::time::Instant::now();
    let o = pcmm::sweep::run_sweep(&opts, &SweepProgress::new())?;
    report_outcome(&o, t0.elapsed().as_secs_f64());
    if shard.count > 1 {
        sayln!(
            "shard {}/{} done; when every shard is: pcmm merge {}/shard-*-of-{}",
            shard.index,
            shard.count,
            opts.out.display(),
            shard.count
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn merge(a: &MergeArgs) -> Result<ExitCode> {
    let out = match &a.out {
        Some(o) => o.clone(),
        None => a.dirs[0]
            .parent()
            .map(Path::to_path_buf)
            .context("give --out: the first folder has no parent")?,
    };
    let t0 = std::time::Instant::now();
    let o = pcmm::sweep::merge(&a.dirs, &out)?;
    report_outcome(&o, t0.elapsed().as_secs_f64());
    Ok(ExitCode::SUCCESS)
}

fn load_params(path: Option<&Path>) -> Result<Params> {
    match path {
        None => Ok(Params::nominal()),
        Some(p) => Ok(scenario::load_params_file(p)?),
    }
}

fn kin(command: KinCommand) -> Result<ExitCode> {
    match command {
        KinCommand::Ik { x, y, z, params } => {
            let p = load_params(params.as_deref())?;
            let q = kinematics::inverse(&p, &(Vector3::new(x, y, z) * 1e-3))?;
            sayln!("q0_mm {}\nq1_mm {}\nq2_mm {}", q[0] * 1e3, q[1] * 1e3, q[2] * 1e3);
            // As `fk`: a pose near a singularity is reported, with the same limits.
            if let Err(e) =
                kinematics::singularity_measures(&p, &q)?.check(&kinematics::SingularityLimits::default())
            {
                sayln!("warning: {e}");
            }
        }
        KinCommand::Fk { q0, q1, q2, params } => {
            let p = load_params(params.as_deref())?;
            let q = [q0 * 1e-3, q1 * 1e-3, q2 * 1e-3];
            let t = kinematics::forward(&p, &q)?;
            sayln!("x_mm {}\ny_mm {}\nz_mm {}", t.x * 1e3, t.y * 1e3, t.z * 1e3);
            let m = kinematics::singularity_measures(&p, &q)?;
            sayln!(
                "singular values of rod directions {:.6} {:.6} {:.6}; min rod elevation {:.6}; min rod/rail alignment {:.6}",
                m.sigma[0],
                m.sigma[1],
                m.sigma[2],
                m.min_elevation,
                m.min_rail_alignment
            );
            if let Err(e) = m.check(&kinematics::SingularityLimits::default()) {
                sayln!("warning: {e}");
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn run_scenario(a: &RunArgs) -> Result<ExitCode> {
    let req = command::RunRequest {
        scenario: a.scenario.clone(),
        out: a.out.clone(),
        seed: a.seed,
        mode: a.mode.map(Into::into),
        viz: a.viz.target(),
    };
    let progress: std::sync::Arc<dyn pcmm::source::TouchProgress> =
        std::sync::Arc::new(crate::cli_progress::RunProgress::new());
    let go = || command::run_scenario_with(&req, &mut Console::stdio(), &progress);
    let report = match a.jobs {
        None => go()?,
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start {n} worker threads: {e}"))?
            .install(go)?,
    };
    Ok(exit_status(report.failed_cases.is_empty()))
}

fn identify(a: &IdentifyArgs) -> Result<ExitCode> {
    let req = command::IdentifyRequest {
        touches: a.touches.clone(),
        scenario: a.scenario.clone(),
        case: a.case.clone(),
        out: a.out.clone(),
        qualification: a.qualification.clone(),
        qualified_through: a.qualified_through.clone(),
    };
    let report = command::identify_measured(&req, &mut Console::stdio())?;
    Ok(exit_status(report.identification.converged()))
}

fn twin_check(a: &TwinCheckArgs) -> Result<ExitCode> {
    let req = command::TwinCheckRequest {
        urdf: a.urdf.clone(),
        scenario: a.scenario.clone(),
        json: a.json,
        poses: usize::from(a.poses),
        check_poses: usize::from(a.check_poses),
        backlash_um: a.backlash_um,
        clearance_um: a.clearance_um,
        viz: a.viz.target(),
    };
    let report = command::twin_check(&req, &mut Console::stdio())?;
    Ok(exit_status(report.passed()))
}

/// Success, or exit status 1: the command ran, but its result failed (a fit that did not
/// converge, a fidelity check out of bounds).
fn exit_status(ok: bool) -> ExitCode {
    if ok { ExitCode::SUCCESS } else { ExitCode::from(1) }
}
