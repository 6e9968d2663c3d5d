//! `pcmm twin check` (the shipped URDF, its defaults) with given stepping settings: each check's
//! verdict and figures, for the levers of docs/twin.md ("Cost of a touch").
//!
//! `cargo run --release --example fidelity_sweep -- ZERO_POSES SETTINGS...`, each SETTINGS as in
//! `examples/phase_sweep.rs`: `transit_dt_us,substeps,iterations[;fine_dt_us,substeps,iterations]`
//! with `@noff` at the end for no [`TwinConfig::feedforward`].

use pcmm::twin::{FidelityOptions, Phase, TwinConfig, fidelity_report};

fn parse_phase(p: &str, split: bool) -> Phase {
    let v: Vec<f64> = p.split(',').map(|x| x.trim().parse().expect("number")).collect();
    Phase {
        dt: v[0] * 1e-6,
        substeps: v[1] as usize,
        iterations: v[2] as usize,
        split,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let zero_poses: usize = args[1].parse().expect("ZERO_POSES");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let urdf = root.join("urdf/pcmm.urdf");
    let m = pcmm::urdf::load_urdf(&urdf).expect("URDF");
    for a in &args[2..] {
        let (settings, noff) = match a.strip_suffix("@noff") {
            Some(s) => (s, true),
            None => (a.as_str(), false),
        };
        let parts: Vec<&str> = settings.split(';').collect();
        let mut cfg = TwinConfig {
            feedforward: !noff,
            ..TwinConfig::default()
        };
        if !parts[0].is_empty() {
            cfg.transit = parse_phase(parts[0], false);
        }
        if let Some(f) = parts.get(1) {
            cfg.fine = parse_phase(f, true);
        }
        let opts = FidelityOptions {
            zero_poses,
            ..FidelityOptions::default()
        };
        let t = std::time::Instant::now();
        let r = fidelity_report(&m, &urdf.display().to_string(), cfg, &opts, &mut ()).expect("report");
        let ratios: Vec<String> = r
            .backlash
            .poses
            .iter()
            .chain(&r.backlash_frictionless.poses)
            .map(|p| {
                format!(
                    "{:.3}{}",
                    p.shift_ratio,
                    p.flank_change_after_nut_travel
                        .map_or(String::new(), |t| format!("@{:.1}um", t * 1e6))
                )
            })
            .collect();
        println!(
            "{a:<30} (a) max {:.1} nm median {:.1} nm {} | (b) {} ratios {} | (c) {} | (d) {} | all {} | {:.0} s",
            r.zero.max_error.unwrap_or(f64::NAN) * 1e9,
            r.zero.median_error.unwrap_or(f64::NAN) * 1e9,
            r.zero.passed,
            r.backlash.passed && r.backlash_frictionless.passed,
            ratios.join(" "),
            r.clearance.passed,
            r.preload.iter().all(|p| p.passed),
            r.passed(),
            t.elapsed().as_secs_f64()
        );
    }
}
