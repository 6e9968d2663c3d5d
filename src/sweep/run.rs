//! Running a grid, or one shard of it, on a thread pool; and merging shards.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use super::SweepError;
use super::exec::{PreparedPoint, plan_points, run_task};
use super::output::write_outputs;
use super::shard::Shard;
use super::source::{point_scenario, source_for};
use super::store::{
    LoadModelRecord, Manifest, Provenance, RecordWriter, manifest_path, read_manifest, read_record_lines,
    read_records, records_path, write_manifest,
};
use crate::loader::{FileUse, OutDir, Writes};
use crate::mechanism::Mechanism;
use crate::plan::sample_volume;
use crate::scenario::Mode;
use crate::scenario::limits::MAX_JOBS;
use crate::scenario::sweep::{GridPoint, SweepSpec};
use crate::scenario::{Scenario, parse_scenario_file};
use crate::simulate::{VERIFICATION_STREAM, rng_for};
use crate::source::{declared_physics, machine_physics};

/// The files a sweep writes into its folder (`*.ext`: the plots, named after the grid).
pub const SWEEP_FILES: &[&str] = &[
    "manifest.json",
    "records.jsonl",
    "sweep.csv",
    "summary.json",
    "summary.md",
    "timing.json",
    "*.svg",
    "*.png",
];

/// How to run a sweep.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// The scenario file.
    pub scenario: PathBuf,
    /// Output folder (a shard writes into `<out>/shard-<k>-of-<n>`).
    pub out: PathBuf,
    /// Worker threads, 1 ..= [`MAX_JOBS`] (default: rayon's, one per core).
    pub jobs: Option<usize>,
    /// The reduced grid.
    pub quick: bool,
    /// Which part of the grid.
    pub shard: Shard,
}

/// Told about the progress of a sweep (from worker threads).
pub trait Progress: Sync {
    /// `total` tasks in this run, of which `done` were finished before.
    fn start(&self, _total: usize, _done: usize) {}
    /// A task finished.
    fn task_done(&self, _point: &GridPoint, _repeat: usize) {}
    /// All tasks finished.
    fn finish(&self) {}
}

impl Progress for () {}

/// What a sweep did.
#[derive(Debug, Clone)]
pub struct SweepOutcome {
    /// The folder written.
    pub dir: PathBuf,
    /// Tasks run now.
    pub tasks_run: usize,
    /// Tasks found finished.
    pub tasks_skipped: usize,
    /// Grid points of this run (this shard's).
    pub points: usize,
    /// Final files written (none for a shard: `pcmm merge` writes them).
    pub outputs: Vec<PathBuf>,
    /// Sum of the tasks' wall times, this run and earlier ones (s).
    pub task_wall_s: f64,
}

/// The scenario, its sweep and the machine.
struct Loaded {
    scenario: Scenario,
    spec: SweepSpec,
    machine: Mechanism,
    provenance: Provenance,
    grid_sha256: String,
}

fn load(path: &Path) -> Result<Loaded, SweepError> {
    let bytes = std::fs::read(path).map_err(|e| SweepError::io(path, e))?;
    let file = path.display().to_string();
    let text = String::from_utf8(bytes.clone()).map_err(|e| SweepError::io(path, e))?;
    let scenario = parse_scenario_file(&text, path)?;
    let mut spec = scenario.sweep.clone().ok_or_else(|| SweepError::Unavailable {
        file: file.clone(),
        line: 0,
        message: "no [sweep] section: nothing to sweep (add a [sweep] table of axes: see the README's section on sweeps)".into(),
    })?;
    let machine = scenario.twin.urdf.load()?;
    // What `check` checks against the machine, before any task runs.
    scenario.check_against(&machine)?;
    // The base scenario's guide friction (the URDF's, with its `[twin.friction_n]`), written out
    // when the grid does not set it (the URDF's alone overrode a `[twin.friction_n]`).
    let mut base_machine = machine.clone();
    scenario.twin.apply(&mut base_machine)?;
    let vl = base_machine.virtual_link()?;
    let guides: Vec<f64> = vl
        .guide_joint
        .iter()
        .map(|&j| base_machine.joints[j].friction)
        .collect();
    if guides.iter().all(|&f| f == guides[0]) {
        for axes in [&mut spec.full, &mut spec.quick] {
            for f in &mut axes.friction {
                f.get_or_insert(guides[0]);
            }
        }
    }
    // The twin's probe (the URDF's, with the scenario's [probe] values) where the grid does not
    // sweep its repeatability or lobing: written out as the axis of an all-physics grid, and for
    // the physics points of a grid mixing analytic ones (whose machine has no probe model)
    // as theirs; the grid point keys then say what the probe is, and the physics source keeps
    // it.
    if let Some(e) = machine.probe.as_ref() {
        let probe = scenario.probe.apply(*e);
        let sweep = toml::from_str::<toml::Table>(&text)
            .ok()
            .and_then(|t| t.get("sweep").and_then(|s| s.as_table()).cloned())
            .unwrap_or_default();
        let given = |k: &str| sweep.contains_key(k);
        let (rep, lob) = (given("probe_repeatability_um"), given("probe_lobing_um"));
        for axes in [&mut spec.full, &mut spec.quick] {
            if !axes.mode.iter().all(|m| *m == Mode::Physics) {
                if !rep && axes.probe_repeatability == [0.0] {
                    axes.physics_probe[0] = Some(probe.repeatability);
                }
                if !lob && axes.probe_lobing == [0.0] {
                    axes.physics_probe[1] = Some(probe.lobing);
                }
                continue;
            }
            if !rep && axes.probe_repeatability == [0.0] {
                axes.probe_repeatability = vec![probe.repeatability];
            }
            if !lob && axes.probe_lobing == [0.0] {
                axes.probe_lobing = vec![probe.lobing];
            }
        }
    }
    let provenance = Provenance::new(path, &bytes, scenario.seed);
    let grid_sha256 = super::store::grid_identity(&text, &machine);
    Ok(Loaded {
        scenario,
        spec,
        machine,
        provenance,
        grid_sha256,
    })
}

fn prepare(l: &Loaded, point: GridPoint) -> Result<PreparedPoint, SweepError> {
    prepare_point(&l.scenario, &l.spec, &l.machine, point)
}

/// Grid point `point` of `spec` on `base` and the machine `machine` (the URDF as read), ready
/// to run: its scenario, source, flank predictor, plans and verification points.
pub fn prepare_point(
    base: &Scenario,
    spec: &SweepSpec,
    machine: &Mechanism,
    point: GridPoint,
) -> Result<PreparedPoint, SweepError> {
    let scenario = point_scenario(base, &point, machine, spec)?;
    let source = source_for(point.mode, &scenario, machine, spec)?;
    let (_, true_backlash) = machine_physics(&scenario, machine, spec.trigger)?;
    // The analytic machine decides its flanks with the data-sheet trigger force; the twin's
    // carriages cannot cross their dead band during the pre-travel (docs/sweeps.md).
    let trigger = (point.mode == crate::scenario::Mode::Analytic).then_some(spec.trigger);
    let predictor = declared_physics(machine, spec.assumed_friction, trigger)?;
    let plans = spec
        .cases
        .iter()
        .map(|&c| plan_points(&scenario, &scenario.cases[c], point.plan, spec))
        .collect();
    let vl = machine.virtual_link()?;
    let count_length = std::array::from_fn(|i| {
        machine.joints[vl.drive_joint[i]]
            .drive
            .as_ref()
            .map_or(0.0, crate::mechanism::Drive::count_length)
    });
    let mut vrng = rng_for(scenario.seed, VERIFICATION_STREAM);
    let verification = sample_volume(&scenario.volume, scenario.verification_points, &mut vrng);
    Ok(PreparedPoint {
        point,
        scenario,
        source,
        predictor,
        true_backlash,
        count_length,
        plans,
        verification,
    })
}

fn manifest_of(l: &Loaded, quick: bool, shard: Shard) -> Manifest {
    let axes = if quick { &l.spec.quick } else { &l.spec.full };
    Manifest {
        provenance: l.provenance.clone(),
        grid_sha256: l.grid_sha256.clone(),
        scenario: l.scenario.name.clone(),
        quick,
        repeats: axes.repeats,
        shard,
        cases: l
            .spec
            .cases
            .iter()
            .map(|&c| l.scenario.cases[c].name.clone())
            .collect(),
        methods: l.spec.methods.clone(),
        points: axes.points(),
        load_model: Some(load_model_record(&l.spec, &l.machine)),
        lab_day: super::lab_output::LabDayRecord::of(&l.scenario),
    }
}

/// What the `load` flank model of `spec` is told of `machine` (the URDF as read).
fn load_model_record(spec: &SweepSpec, machine: &Mechanism) -> LoadModelRecord {
    let declared: Option<f64> = machine.virtual_link().ok().and_then(|vl| {
        let f: Vec<f64> = vl
            .guide_joint
            .iter()
            .map(|&j| machine.joints[j].friction)
            .collect();
        f.iter().all(|&x| x == f[0]).then(|| f[0])
    });
    LoadModelRecord {
        assumed_friction_n: spec.assumed_friction.or(declared),
        friction_from: if spec.assumed_friction.is_some() {
            "assumed_friction_n".into()
        } else {
            "urdf".into()
        },
        analytic_trigger_force_n: [spec.trigger.lateral, spec.trigger.axial],
        load_margin_n: spec.load_margin,
    }
}

/// `m` after the JSON round trip of [`write_manifest`] and [`read_manifest`].
fn round_trip(m: Manifest) -> Result<Manifest, SweepError> {
    let text = serde_json::to_string_pretty(&m).map_err(|e| SweepError::Mismatch(e.to_string()))?;
    serde_json::from_str(&(text + "\n")).map_err(|e| SweepError::Mismatch(e.to_string()))
}

/// The folder a run of `opts` writes into.
#[must_use]
pub fn run_dir(opts: &SweepOptions) -> PathBuf {
    if opts.shard.count > 1 {
        opts.out
            .join(format!("shard-{}-of-{}", opts.shard.index, opts.shard.count))
    } else {
        opts.out.clone()
    }
}

/// Run the sweep of `opts.scenario` (its `[sweep]` grid, or the `--quick` one): every task of
/// this shard that the folder does not hold yet, in parallel, each record appended as it ends;
/// then, for the whole grid, the final files from all records.
pub fn run_sweep(opts: &SweepOptions, progress: &dyn Progress) -> Result<SweepOutcome, SweepError> {
    if opts.shard.count == 0 || opts.shard.index >= opts.shard.count {
        return Err(SweepError::Mismatch(format!(
            "shard {}/{}: expected K/N with 0 ≤ K < N",
            opts.shard.index, opts.shard.count
        )));
    }
    if let Some(n) = opts.jobs.filter(|n| !(1..=MAX_JOBS).contains(n)) {
        return Err(SweepError::Jobs(n));
    }
    let l = load(&opts.scenario)?;
    // The grid values after the JSON round trip of the stored manifest, as a resumed and a
    // merged run see them (the points are prepared from these).
    let manifest = round_trip(manifest_of(&l, opts.quick, opts.shard))?;
    let dir = run_dir(opts);
    // The folder, checked and locked as every command's (two sweeps, or a sweep and a run, into
    // one folder would mix their records), for as long as the sweep writes into it.
    let writes = Writes {
        files: SWEEP_FILES.iter().map(|s| (*s).to_string()).collect(),
        inputs: std::iter::once(FileUse::new("the scenario", &opts.scenario))
            .chain(
                l.scenario
                    .twin
                    .urdf
                    .file()
                    .map(|p| FileUse::new("the machine description", p)),
            )
            .collect(),
        others: Vec::new(),
    };
    let _held = OutDir::open(Some(&dir), "", &writes)?;
    // Every point of the shard is prepared before the manifest is written, so that what
    // cannot run fails at once and leaves no manifest behind.
    let prepared: Vec<PreparedPoint> = manifest
        .points
        .iter()
        .filter(|p| opts.shard.owns(p.index))
        .map(|p| prepare(&l, *p))
        .collect::<Result<_, _>>()?;
    let no_records = std::fs::metadata(records_path(&dir)).map_or(true, |m| m.len() == 0);
    match read_manifest(&dir)? {
        // A folder where no task was recorded holds nothing to keep: it takes this sweep.
        Some(old) if !no_records => {
            manifest.check_same_sweep(&old, &dir.display().to_string())?;
            if old.shard != manifest.shard {
                return Err(SweepError::Mismatch(format!(
                    "{} holds shard {}/{}, not {}/{}",
                    dir.display(),
                    old.shard.index,
                    old.shard.count,
                    opts.shard.index,
                    opts.shard.count
                )));
            }
            // The same sweep: its manifest names the scenario file as it is now.
            write_manifest(&dir, &manifest)?;
        }
        _ => write_manifest(&dir, &manifest)?,
    }
    let done = read_records(&dir, &manifest)?;
    // The tasks are counted and run from their index (point slot × repeat), never listed: a
    // grid × repeats list is as large as the sweep.
    let repeats = manifest.repeats;
    let total = prepared.len() * repeats;
    let pending = |t: &usize| !done.contains_key(&(prepared[t / repeats].point.index, t % repeats));
    let to_run = (0..total).filter(pending).count();
    progress.start(total, total - to_run);
    let writer = RecordWriter::open(&dir)?;
    let work = || {
        (0..total).into_par_iter().filter(pending).try_for_each(|t| {
            let (slot, r) = (t / repeats, t % repeats);
            let p = &prepared[slot];
            let rec = run_task(p, &l.spec, r)?;
            writer.append(&rec)?;
            progress.task_done(&p.point, r);
            Ok::<(), SweepError>(())
        })
    };
    match opts.jobs {
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SweepError::Mismatch(format!("cannot start {n} worker threads: {e}")))?
            .install(work)?,
        None => work()?,
    }
    progress.finish();
    let records = read_records(&dir, &manifest)?;
    let task_wall_s = records.values().map(|r| r.wall_s).sum();
    let outputs = if opts.shard.count == 1 {
        write_outputs(&dir, &manifest, &records)?
    } else {
        Vec::new()
    };
    Ok(SweepOutcome {
        dir,
        tasks_run: to_run,
        tasks_skipped: total - to_run,
        points: prepared.len(),
        outputs,
        task_wall_s,
    })
}

/// Join the shard folders `dirs` (every shard of one sweep, each complete) into `out`: the
/// records and exactly the final files of an unsharded run.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<SweepOutcome, SweepError> {
    let mut manifests = Vec::new();
    for d in dirs {
        let m = read_manifest(d)?
            .ok_or_else(|| SweepError::io(&d.join("manifest.json"), "no sweep here (no manifest.json)"))?;
        manifests.push(m);
    }
    let Some(first) = manifests.first().cloned() else {
        return Err(SweepError::Mismatch(
            "nothing to merge: give the shard folders".into(),
        ));
    };
    let count = first.shard.count;
    let mut seen = vec![None; count];
    for (d, m) in dirs.iter().zip(&manifests) {
        first.check_same_sweep(m, &d.display().to_string())?;
        if m.shard.count != count {
            return Err(SweepError::Mismatch(format!(
                "{} is shard {}/{}, the others are of {count}",
                d.display(),
                m.shard.index,
                m.shard.count
            )));
        }
        if let Some(other) = seen[m.shard.index].replace(d.clone()) {
            return Err(SweepError::Mismatch(format!(
                "shard {}/{count} given twice: {} and {}",
                m.shard.index,
                other.display(),
                d.display()
            )));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(SweepError::Mismatch(format!("shard {k}/{count} is missing")));
    }
    let mut records = super::store::RecordLines::new();
    for (d, m) in dirs.iter().zip(&manifests) {
        let recs = read_record_lines(d, m)?;
        let owned = m.points.iter().filter(|p| m.shard.owns(p.index)).count() * m.repeats;
        let mine = recs.keys().filter(|(p, _)| m.shard.owns(*p)).count();
        if mine < owned {
            return Err(SweepError::Mismatch(format!(
                "{}: {} of its {owned} tasks are missing: run that shard again (it resumes)",
                d.display(),
                owned - mine
            )));
        }
        records.extend(recs);
    }
    let mut manifest = first;
    manifest.shard = Shard::WHOLE;
    if out.exists()
        && dirs
            .iter()
            .any(|d| d.canonicalize().ok() == out.canonicalize().ok())
    {
        return Err(SweepError::Mismatch(format!(
            "{} is one of the shards: merge into another folder",
            out.display()
        )));
    }
    let mut inputs = Vec::new();
    for d in dirs {
        inputs.push(FileUse::new("a shard's manifest", manifest_path(d)));
        inputs.push(FileUse::new("a shard's records", records_path(d)));
    }
    let writes = Writes {
        files: SWEEP_FILES.iter().map(|s| (*s).to_string()).collect(),
        inputs,
        others: Vec::new(),
    };
    let _held = OutDir::open(Some(out), "", &writes)?;
    if let Some(old) = read_manifest(out)? {
        manifest.check_same_sweep(&old, &out.display().to_string())?;
    }
    write_manifest(out, &manifest)?;
    let path = records_path(out);
    let mut text = String::new();
    for (line, _) in records.values() {
        text.push_str(line);
        text.push('\n');
    }
    crate::loader::write_atomic(&path, text.as_bytes()).map_err(|e| SweepError::io(&path, e))?;
    let records = read_records(out, &manifest)?;
    let outputs = write_outputs(out, &manifest, &records)?;
    Ok(SweepOutcome {
        dir: out.to_path_buf(),
        tasks_run: 0,
        tasks_skipped: records.len(),
        points: manifest.points.len(),
        outputs,
        task_wall_s: records.values().map(|r| r.wall_s).sum(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found running `pcmm sweep scenarios/acceptance.toml`: in a grid mixing analytic and
    /// physics points that does not sweep the probe, the twin's points lost the URDF's TP20
    /// scatter and lobing (σ 0 and 0 µm, an ideal probe), because only an all-physics grid
    /// was given them. Its physics points now take the URDF's; its analytic points keep 0.
    #[test]
    fn a_mixed_grid_s_physics_points_keep_the_urdf_s_probe() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR"));
        let l = load(&root.join("scenarios/acceptance.toml")).unwrap_or_else(|e| panic!("{e}"));
        let probe = l.scenario.probe.apply(*l.machine.probe.as_ref().unwrap());
        assert!(probe.repeatability > 0.0 && probe.lobing > 0.0);
        for axes in [&l.spec.full, &l.spec.quick] {
            for p in axes.points() {
                let want = match p.mode {
                    Mode::Physics => [probe.repeatability, probe.lobing],
                    Mode::Analytic => [0.0; 2],
                };
                assert_eq!([p.probe_repeatability, p.probe_lobing], want, "{}", p.key());
            }
        }
        let modes: Vec<Mode> = l.spec.full.points().iter().map(|p| p.mode).collect();
        assert!(modes.contains(&Mode::Physics) && modes.contains(&Mode::Analytic));
    }
}
