//! The records of a sweep on disk: `manifest.json` (what grid, from which scenario and tool,
//! which shard) and `records.jsonl` (one finished task per line, appended and flushed as each
//! task ends). A rerun reads them back, drops a torn last line (a kill during a write) and
//! runs only the tasks that are missing.

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use serde::{Deserialize, Serialize};

use super::SweepError;
use super::exec::TaskRecord;
use super::shard::Shard;
use crate::scenario::sweep::GridPoint;

/// Where the results came from.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Provenance {
    /// Always `pcmm`.
    pub tool: String,
    /// The tool's version.
    pub version: String,
    /// The git commit the tool was built from, when known.
    pub git_commit: Option<String>,
    /// File name of the scenario (without its folder, which differs between machines).
    pub scenario_file: String,
    /// SHA-256 of the scenario file's bytes (hex).
    pub scenario_sha256: String,
    /// The scenario's seed.
    pub seed: u64,
}

impl Provenance {
    /// The provenance of a sweep of the scenario file `file` with contents `bytes`.
    #[must_use]
    pub fn new(file: &Path, bytes: &[u8], seed: u64) -> Self {
        use sha2::Digest;
        let hash = sha2::Sha256::digest(bytes);
        Self {
            tool: "pcmm".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            git_commit: option_env!("PCMM_GIT_COMMIT").map(str::to_string),
            scenario_file: file.file_name().map_or_else(
                || file.display().to_string(),
                |n| n.to_string_lossy().into_owned(),
            ),
            scenario_sha256: hash.iter().map(|b| format!("{b:02x}")).collect(),
            seed,
        }
    }

    /// One line for text outputs.
    #[must_use]
    pub fn line(&self) -> String {
        format!(
            "{} {} (commit {}), scenario {} (sha256 {}), seed {}",
            self.tool,
            self.version,
            self.git_commit.as_deref().unwrap_or("unknown"),
            self.scenario_file,
            self.scenario_sha256,
            self.seed
        )
    }
}

/// What identifies a sweep's results, whatever the file's layout: SHA-256 (hex) of the
/// scenario's values (parsed, keys in order; comments, blank lines, spacing and key order do
/// not count, nor the `description` and the URDF's path) and of the machine description read
/// from that URDF. Two sweeps with the same identity, grid, repeats, cases and methods compute
/// the same tasks.
#[must_use]
pub fn grid_identity(scenario_text: &str, machine: &crate::mechanism::Mechanism) -> String {
    use sha2::Digest;
    let mut values = toml::from_str::<toml::Table>(scenario_text).unwrap_or_default();
    values.remove("description");
    if let Some(toml::Value::Table(twin)) = values.get_mut("twin") {
        twin.remove("urdf");
    }
    let mut canon = String::new();
    canonical(&toml::Value::Table(values), &mut canon);
    let mut h = sha2::Sha256::new();
    h.update(canon.as_bytes());
    h.update(b"\nmachine\n");
    h.update(format!("{machine:?}").as_bytes());
    h.finalize().iter().map(|b| format!("{b:02x}")).collect()
}

/// `v` as text with every table's keys sorted (one spelling per value).
fn canonical(v: &toml::Value, out: &mut String) {
    use std::fmt::Write as _;
    match v {
        toml::Value::Table(t) => {
            let mut keys: Vec<&String> = t.keys().collect();
            keys.sort();
            out.push('{');
            for k in keys {
                let _ = write!(out, "{k:?}=");
                canonical(&t[k.as_str()], out);
                out.push(',');
            }
            out.push('}');
        }
        toml::Value::Array(a) => {
            out.push('[');
            for x in a {
                canonical(x, out);
                out.push(',');
            }
            out.push(']');
        }
        toml::Value::String(x) => {
            let _ = write!(out, "{x:?}");
        }
        toml::Value::Integer(x) => {
            let _ = write!(out, "i{x}");
        }
        toml::Value::Float(x) => {
            let _ = write!(out, "f{x:?}");
        }
        toml::Value::Boolean(x) => {
            let _ = write!(out, "{x}");
        }
        toml::Value::Datetime(x) => {
            let _ = write!(out, "d{x}");
        }
    }
}

/// What a sweep folder holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Tool and scenario (the file that started or last resumed the sweep).
    pub provenance: Provenance,
    /// What identifies the results ([`grid_identity`]); empty in a manifest of an older pcmm.
    #[serde(default)]
    pub grid_sha256: String,
    /// Scenario name.
    pub scenario: String,
    /// The `--quick` grid.
    pub quick: bool,
    /// Repeats per grid point.
    pub repeats: usize,
    /// Which part of the grid this folder runs.
    pub shard: Shard,
    /// Case names, in order.
    pub cases: Vec<String>,
    /// Fit methods, in order.
    pub methods: Vec<super::Method>,
    /// The whole grid (every shard's manifest lists all of it).
    pub points: Vec<GridPoint>,
    /// What the `load` flank model is told (absent in a manifest of an older pcmm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_model: Option<LoadModelRecord>,
    /// The lab day around every fit (absent without `[qualification]` and `[acceptance]`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lab_day: Option<super::lab_output::LabDayRecord>,
}

/// What the `load` flank model is told of the machine: the URDF's declared masses, this guide
/// friction, and the data-sheet trigger force on analytic grid points only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LoadModelRecord {
    /// The guide friction it assumes on every axis (N): `[sweep] assumed_friction_n`, or the
    /// URDF's declared friction (`None` when the URDF declares different ones per guide: each
    /// its own).
    pub assumed_friction_n: Option<f64>,
    /// Where that friction comes from: `"assumed_friction_n"` or `"urdf"`.
    pub friction_from: String,
    /// The trigger force it is given on analytic grid points (N, lateral and axial); none on
    /// physics grid points.
    pub analytic_trigger_force_n: [f64; 2],
    /// Touches whose predicted nut load is within this of zero are left out (N).
    pub load_margin_n: f64,
}

impl LoadModelRecord {
    /// One line for a summary: what the load model was told.
    #[must_use]
    pub fn line(&self) -> String {
        let friction = match (self.assumed_friction_n, self.friction_from.as_str()) {
            (Some(f), "assumed_friction_n") => {
                format!("an assumed guide friction of {f} N (`assumed_friction_n`)")
            }
            (Some(f), _) => format!("the URDF's declared guide friction, {f} N"),
            (None, _) => "each guide's friction as the URDF declares it".to_string(),
        };
        format!(
            "Load model (flank model `load`): the URDF's declared masses, {friction}, the nominal geometry; the data-sheet trigger force ({} N lateral, {} N axial) on analytic grid points, none on physics ones; touches within {} N of zero load left out.",
            self.analytic_trigger_force_n[0], self.analytic_trigger_force_n[1], self.load_margin_n
        )
    }
}

impl Manifest {
    /// `Ok` when `other` describes the same sweep (shards aside): the same tool, scenario
    /// values and machine ([`grid_identity`]; not the file's bytes, so a comment edit resumes),
    /// grid, repeats, cases and methods. Grid points are compared by their keys: their values
    /// may have been through a JSON round trip.
    pub fn check_same_sweep(&self, other: &Self, what: &str) -> Result<(), SweepError> {
        let keys = |m: &Self| m.points.iter().map(GridPoint::key).collect::<Vec<_>>();
        let tool = |p: &Provenance| (p.tool.clone(), p.version.clone(), p.git_commit.clone());
        let why = if tool(&self.provenance) != tool(&other.provenance) {
            format!(
                "it was made by {}, this is {}",
                other.provenance.line(),
                self.provenance.line()
            )
        } else if self.grid_sha256 != other.grid_sha256 || self.provenance.seed != other.provenance.seed {
            format!(
                "the scenario's values or the machine differ from those of {} (comments and layout do not count)",
                other.provenance.scenario_file
            )
        } else if self.quick != other.quick {
            "one is a --quick sweep, the other not".into()
        } else if (&self.scenario, self.repeats, &self.cases, &self.methods)
            != (&other.scenario, other.repeats, &other.cases, &other.methods)
            || keys(self) != keys(other)
        {
            "its grid, repeats, cases or methods differ".into()
        } else {
            return Ok(());
        };
        Err(SweepError::Mismatch(format!(
            "{what} belongs to another sweep: {why}; its records are not this sweep's: give another --out, or remove {what} to start again"
        )))
    }
}

/// Paths of a sweep folder.
#[must_use]
pub fn manifest_path(dir: &Path) -> PathBuf {
    dir.join("manifest.json")
}

/// Path of the records file.
#[must_use]
pub fn records_path(dir: &Path) -> PathBuf {
    dir.join("records.jsonl")
}

/// Read the manifest of `dir`, if there is one.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>, SweepError> {
    let path = manifest_path(dir);
    match std::fs::read_to_string(&path) {
        Ok(text) => serde_json::from_str(&text)
            .map(Some)
            .map_err(|e| SweepError::io(&path, format!("not a sweep manifest: {e}"))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(SweepError::io(&path, e)),
    }
}

/// Write the manifest of `dir`.
pub fn write_manifest(dir: &Path, m: &Manifest) -> Result<(), SweepError> {
    let path = manifest_path(dir);
    let text = serde_json::to_string_pretty(m).map_err(|e| SweepError::io(&path, e))?;
    crate::loader::write_atomic(&path, (text + "\n").as_bytes()).map_err(|e| SweepError::io(&path, e))
}

/// The finished tasks of `dir`, keyed by (point, repeat). A last line without its newline (a
/// write cut by a kill) is dropped and cut from the file; any other unreadable line is an error
/// naming it. Records of points not in `manifest`'s grid are an error.
pub fn read_records(
    dir: &Path,
    manifest: &Manifest,
) -> Result<BTreeMap<(usize, usize), TaskRecord>, SweepError> {
    Ok(read_record_lines(dir, manifest)?
        .into_iter()
        .map(|(k, (_, r))| (k, r))
        .collect())
}

/// Records by (point, repeat), each with its line as written.
pub type RecordLines = BTreeMap<(usize, usize), (String, TaskRecord)>;

/// [`read_records`] with each record's line as written (a merge copies the lines, so that the
/// numbers are parsed from the same text as in the shards).
pub fn read_record_lines(dir: &Path, manifest: &Manifest) -> Result<RecordLines, SweepError> {
    let path = records_path(dir);
    let bytes = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(BTreeMap::new()),
        Err(e) => return Err(SweepError::io(&path, e)),
    };
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |p| p + 1);
    if complete < bytes.len() {
        let f = OpenOptions::new()
            .write(true)
            .open(&path)
            .map_err(|e| SweepError::io(&path, e))?;
        f.set_len(complete as u64).map_err(|e| SweepError::io(&path, e))?;
    }
    let text = std::str::from_utf8(&bytes[..complete]).map_err(|e| SweepError::io(&path, e))?;
    let mut out = BTreeMap::new();
    for (n, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let r: TaskRecord = serde_json::from_str(line)
            .map_err(|e| SweepError::io(&path, format!("line {}: not a task record: {e}", n + 1)))?;
        let expected = manifest.points.get(r.point).map(GridPoint::key);
        if expected.as_deref() != Some(r.key.as_str()) || r.repeat >= manifest.repeats {
            return Err(SweepError::Mismatch(format!(
                "{}: line {}: task `{}` repeat {} is not in this sweep's grid",
                path.display(),
                n + 1,
                r.key,
                r.repeat
            )));
        }
        out.entry((r.point, r.repeat)).or_insert((line.to_string(), r));
    }
    Ok(out)
}

/// Appends finished tasks to `records.jsonl`, one line each, written whole and flushed.
pub struct RecordWriter {
    file: Mutex<File>,
    path: PathBuf,
}

impl RecordWriter {
    /// Open (create) the records file of `dir` for appending.
    pub fn open(dir: &Path) -> Result<Self, SweepError> {
        let path = records_path(dir);
        let file = OpenOptions::new()
            .create(true)
            .append(true)
            .open(&path)
            .map_err(|e| SweepError::io(&path, e))?;
        Ok(Self {
            file: Mutex::new(file),
            path,
        })
    }

    /// Append one record.
    pub fn append(&self, r: &TaskRecord) -> Result<(), SweepError> {
        let mut line = serde_json::to_string(r).map_err(|e| SweepError::io(&self.path, e))?;
        line.push('\n');
        let mut f = self
            .file
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f.write_all(line.as_bytes())
            .and_then(|()| f.flush())
            .map_err(|e| SweepError::io(&self.path, e))
    }
}
