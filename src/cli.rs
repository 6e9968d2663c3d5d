//! Argument parsing (clap, validation only) and dispatch to the library.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use nalgebra::Vector3;

use pcmm::identify::{Touch, predicted_covariance};

/// Print to stdout; a closed pipe (`pcmm run … | head`) is not an error worth a panic.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = write!(std::io::stdout(), $($arg)*);
    }};
}
macro_rules! sayln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}
use pcmm::kinematics::{self, Params};
use pcmm::report;
use pcmm::scenario::{self, Scenario};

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
}

#[derive(Debug, Subcommand)]
enum TwinCommand {
    /// Print the nominal virtual-link model derived from the URDF and the twin's fidelity
    /// figures: (a) all imperfections zero, (b) backlash, (c) clearance.
    Check(TwinCheckArgs),
}

#[derive(Debug, Args)]
struct TwinCheckArgs {
    /// URDF of the machine (default: the scenario's, else urdf/pcmm.urdf).
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// Scenario whose [twin] overrides to apply.
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Poses of check (a), spread over the verification volume.
    #[arg(long, default_value_t = 50)]
    poses: usize,
    /// Backlash width for check (b), µm.
    #[arg(long, default_value_t = 10.0)]
    backlash_um: f64,
    /// Clearance for check (c), µm (radial = axial, on every clearance site).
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
    #[command(flatten)]
    viz: VizArgs,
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

/// Run the parsed command.
pub fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Command::Run(a) => run_scenario(&a),
        Command::Check { scenario } => {
            let s = scenario::load_scenario(&scenario)?;
            sayln!(
                "{}: ok — scenario `{}`, {} artifact(s), {} case(s), {} repeat(s)",
                scenario.display(),
                s.name,
                s.artifacts.len(),
                s.cases.len(),
                s.repeats
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Kin { command } => kin(command),
        Command::Identify(a) => identify(&a),
        Command::Twin {
            command: TwinCommand::Check(a),
        } => twin_check(&a),
    }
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

fn out_dir(explicit: Option<&Path>, default: String) -> Result<PathBuf> {
    let dir = explicit.map_or_else(|| PathBuf::from("out").join(default), Path::to_path_buf);
    fs::create_dir_all(&dir).with_context(|| format!("cannot create output folder {}", dir.display()))?;
    Ok(dir)
}

fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

fn run_scenario(a: &RunArgs) -> Result<ExitCode> {
    let mut s: Scenario = scenario::load_scenario(&a.scenario)?;
    if let Some(seed) = a.seed {
        s.seed = seed;
    }
    let dir = out_dir(a.out.as_deref(), s.name.clone())?;
    let result = match a.viz.target() {
        None => scenario::run(&s, &mut ()),
        Some(target) => {
            let mut rec = pcmm::viz::Recorder::open(&target, &s.name)?;
            match pcmm::urdf::load_urdf(Path::new(&s.twin.urdf)) {
                Ok(m) => rec.log_machine(&m)?,
                Err(e) => eprintln!("warning: the machine is not drawn: {e}"),
            }
            rec.log_artifacts(&s)?;
            let r = scenario::run(&s, &mut rec);
            rec.finish()?;
            if let Some(p) = &a.viz.rrd {
                sayln!("wrote {}", p.display());
            }
            r
        }
    };
    say!("{}", report::run_table(&result));
    let json = serde_json::to_string_pretty(&report::results_json(&result))?;
    write_file(&dir.join("results.json"), json.as_bytes())?;
    let rows: Vec<report::TouchRow<'_>> = result
        .cases
        .iter()
        .flat_map(|c| {
            c.touches.iter().map(|t| report::TouchRow {
                case: &c.case.name,
                touch: t,
            })
        })
        .collect();
    let mut csv = Vec::new();
    report::write_touches(&mut csv, &rows)?;
    write_file(&dir.join("touches.csv"), &csv)?;
    sayln!(
        "\nwrote {} and {}",
        dir.join("results.json").display(),
        dir.join("touches.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

fn identify(a: &IdentifyArgs) -> Result<ExitCode> {
    let s = scenario::load_scenario(&a.scenario)?;
    let case = match &a.case {
        None => &s.cases[0],
        Some(name) => match s.cases.iter().find(|c| &c.name == name) {
            Some(c) => c,
            None => {
                let names: Vec<&str> = s.cases.iter().map(|c| c.name.as_str()).collect();
                bail!(
                    "{}: no case named `{name}` (cases: {})",
                    a.scenario.display(),
                    names.join(", ")
                )
            }
        },
    };
    let file = a.touches.display().to_string();
    let touches: Vec<Touch> = report::load_touches(&a.touches, Some(&case.name), s.artifacts.len())?;
    for (j, t) in touches.iter().enumerate() {
        if !case.spheres.contains(&t.sphere) {
            bail!(
                "{file}: touch {} is on sphere {}, which case `{}` does not use",
                j + 1,
                t.sphere + 1,
                case.name
            );
        }
    }
    let n = touches.len();
    let problem = pcmm::identify::Problem {
        touches,
        unknowns: case.unknowns.clone(),
        base: s.nominal_model(),
    };
    let settings = pcmm::identify::SolverSettings::default();
    let id = pcmm::identify::solve(&problem, &settings, &mut ());
    say!("{}", report::identify_table(&s, &case.name, &id, &file));
    let predicted = (s.sigma_q > 0.0)
        .then(|| predicted_covariance(&problem, &id.model, s.sigma_q, settings.rank_tolerance))
        .flatten();
    let case_json = report::case_json(&report::CaseInput {
        case,
        touches: n,
        misses: &[],
        id: &id,
        truth: None,
        predicted: predicted.as_ref(),
        verification: None,
        summary: None,
    });
    let json = report::ResultsJson {
        scenario: s.name.clone(),
        description: s.description.clone(),
        source: format!("measured: {file}"),
        seed: s.seed,
        repeats: 1,
        q_sigma_um: s.sigma_q * 1e6,
        cases: vec![case_json],
    };
    let dir = out_dir(a.out.as_deref(), format!("{}-identify", s.name))?;
    write_file(
        &dir.join("results.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;
    sayln!("\nwrote {}", dir.join("results.json").display());
    Ok(if id.converged() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn twin_check(a: &TwinCheckArgs) -> Result<ExitCode> {
    use pcmm::twin::{TwinConfig, backlash_check, clearance_check, fidelity_poses, zero_check};
    let scenario = a.scenario.as_deref().map(scenario::load_scenario).transpose()?;
    let urdf = a
        .urdf
        .clone()
        .or_else(|| scenario.as_ref().map(|s| PathBuf::from(&s.twin.urdf)))
        .unwrap_or_else(|| PathBuf::from("urdf/pcmm.urdf"));
    let mut mech = pcmm::urdf::load_urdf(&urdf)?;
    if let Some(s) = &scenario {
        s.twin.apply(&mut mech)?;
    }
    if !(a.backlash_um > 0.0 && a.clearance_um > 0.0) {
        bail!("--backlash-um and --clearance-um must be positive");
    }
    let vl = mech.virtual_link()?;
    let cfg = TwinConfig::default();
    let volume = pcmm::simulate::VerificationVolume::default();
    let t0 = std::time::Instant::now();
    let poses = fidelity_poses(&volume, a.poses);
    let zero = match a.viz.target() {
        None => zero_check(&mech, cfg, &poses, &mut ())?,
        Some(target) => {
            let mut rec = pcmm::viz::Recorder::open(&target, "twin check")?;
            rec.log_machine(&mech)?;
            let z = zero_check(&mech, cfg, &poses, &mut rec)?;
            rec.finish()?;
            z
        }
    };
    let wall = t0.elapsed().as_secs_f64();
    let at = Vector3::new(0.02, -0.01, 0.17);
    let b = backlash_check(&mech, cfg, 0, a.backlash_um * 1e-6, None, at)?;
    let b0 = backlash_check(&mech, cfg, 0, a.backlash_um * 1e-6, Some(0.0), at)?;
    let c = clearance_check(&mech, cfg, a.clearance_um * 1e-6, at)?;
    let p = vl.params;
    if a.json {
        let v = serde_json::json!({
            "urdf": urdf.display().to_string(),
            "nominal": {"l0": p.rod[0] * 1e3, "l1": p.rod[1] * 1e3, "l2": p.rod[2] * 1e3, "lp": p.probe * 1e3,
                        "q_home_mm": vl.q_home.map(|q| q * 1e3), "joint_radius_difference_mm": vl.joint_radius_difference * 1e3},
            "zero_imperfection_poses": zero.poses,
            "zero_imperfection_max_error_nm": zero.max_error * 1e9,
            "zero_imperfection_median_error_nm": zero.median_error * 1e9,
            "zero_imperfection_steps": zero.steps,
            "zero_imperfection_wall_s": wall,
            "backlash_um": a.backlash_um,
            "backlash_shift_ratio": b.shift_ratio,
            "backlash_tip_shift_um": b.tip_shift * 1e6,
            "backlash_tip_shift_for_b_um": b.tip_shift_for_b * 1e6,
            "backlash_flank_changed": b.flank_changed,
            "backlash_flank_change_after_nut_travel_um": b.flank_change_after_nut_travel.map(|x| x * 1e6),
            "backlash_guide_friction_n": b.friction,
            "backlash_frictionless_shift_ratio": b0.shift_ratio,
            "clearance_um": a.clearance_um,
            "clearance_tip_error_um": c.tip_error * 1e6,
            "clearance_bound_um": c.bound * 1e6,
            "clearance_free_tip_error_um": c.tip_error_without * 1e6,
        });
        sayln!("{}", serde_json::to_string_pretty(&v)?);
        return Ok(ExitCode::SUCCESS);
    }
    sayln!(
        "Twin of {} — nominal virtual-link model derived from the URDF",
        urdf.display()
    );
    sayln!(
        "  l0 = {:.9} mm, l1 = {:.9} mm, l2 = {:.9} mm, lp = {:.9} mm",
        p.rod[0] * 1e3,
        p.rod[1] * 1e3,
        p.rod[2] * 1e3,
        p.probe * 1e3
    );
    sayln!(
        "  home q = {:.6} / {:.6} / {:.6} mm; carriage travel = q + {:.6} mm",
        vl.q_home[0] * 1e3,
        vl.q_home[1] * 1e3,
        vl.q_home[2] * 1e3,
        vl.joint_radius_difference * 1e3
    );
    sayln!(
        "\n(a) all imperfections zero, {} poses over the verification volume, after settling:",
        zero.poses
    );
    sayln!(
        "    |tip − FK(encoder q)| max {:.1} nm, median {:.1} nm  ({} steps, {:.1} s wall)",
        zero.max_error * 1e9,
        zero.median_error * 1e9,
        zero.steps,
        wall
    );
    for (label, r) in [("machine's guide friction", &b), ("no guide friction", &b0)] {
        sayln!(
            "\n(b) backlash {:.1} µm on axis 0, {label} ({:.2} N), gravity on: pose approached with q0 rising, then falling",
            a.backlash_um,
            r.friction
        );
        sayln!(
            "    carriage − nut offset {:+.3} µm → {:+.3} µm: shift ratio {:.4}; tip shift {:.3} µm (analytic for that shift {:.3} µm, for a q error of b {:.3} µm)",
            r.offset_increasing * 1e6,
            r.offset_decreasing * 1e6,
            r.shift_ratio,
            r.tip_shift * 1e6,
            r.tip_shift_expected * 1e6,
            r.tip_shift_for_b * 1e6
        );
        match (r.flank_changed, r.flank_change_after_nut_travel) {
            (true, Some(t)) => sayln!(
                "    the loaded flank changed {:.1} µm of nut travel after the reversal",
                t * 1e6
            ),
            (true, None) => sayln!("    the loaded flank changed"),
            (false, _) => {
                sayln!("    no flank change: the gravity preload holds the carriage on one flank of the nut")
            }
        }
    }
    sayln!(
        "\n(c) clearance {:.1} µm in every effector joint, gravity on:",
        a.clearance_um
    );
    sayln!(
        "    tip error {:.3} µm (without clearance {:.3} µm); geometric bound {:.3} µm",
        c.tip_error * 1e6,
        c.tip_error_without * 1e6,
        c.bound * 1e6
    );
    Ok(ExitCode::SUCCESS)
}
