//! Shared helpers: paths of shipped files, running the CLI.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use pcmm::scenario::{Scenario, load_scenario};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn shipped(name: &str) -> PathBuf {
    root().join("scenarios").join(name)
}

pub fn shipped_scenarios() -> Vec<(String, Scenario)> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v.into_iter()
        .map(|p| (p.display().to_string(), load_scenario(&p).unwrap()))
        .collect()
}

pub fn pcmm(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pcmm"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run pcmm")
}

pub fn pcmm_env(args: &[&str], dir: &Path, env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_pcmm"));
    c.args(args).current_dir(dir);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run pcmm")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}
