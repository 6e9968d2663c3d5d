//! `pcmm serve --rrd`: a physics session logged to a recording, read back from the file: each
//! PtMeas's reported centre, the twin's poses and triggers, the paths, the errors as events.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

use nalgebra::Vector3;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

use super::ippdme::{Client, mm, values};
use crate::harness::root;

/// The chunks of an .rrd file.
fn chunks(path: &std::path::Path) -> Vec<Chunk> {
    let file = BufReader::new(std::fs::File::open(path).unwrap());
    DecoderApp::decode_lazy(file)
        .map(|m| m.unwrap())
        .filter_map(|m| match m {
            LogMsg::ArrowMsg(_, a) => Some(Chunk::from_arrow_msg(&a).unwrap()),
            _ => None,
        })
        .collect()
}

#[test]
fn a_served_session_writes_its_ptmeas_points_to_the_recording() {
    let tmp = tempfile::tempdir().unwrap();
    let rrd = tmp.path().join("session.rrd");
    let file = root().join("tests/data/ippdme/ideal_physics.toml");
    let mut child = Command::new(env!("CARGO_BIN_EXE_pcmm"))
        .args([
            "serve",
            file.to_str().unwrap(),
            "--listen",
            "127.0.0.1:0",
            "--time-scale",
            "0",
        ])
        .args(["--rrd", rrd.to_str().unwrap()])
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    let addr = first.trim().parse().expect("the address on the first line");
    let scenario = pcmm::scenario::load_scenario(&file).unwrap();
    let a = &scenario.artifacts[0];
    let (big_r, r) = (a.radius * 1e3, scenario.ball_radius * 1e3);
    let c0 = a.center * 1e3;
    let clear = big_r + r + 10.0;
    let mut c = Client::connect(addr);
    c.ok("StartSession()");
    c.ok("Home()");
    c.ok("SetProp(Tool.PtMeasPar.Approach(2), Tool.PtMeasPar.Search(2), Tool.GoToPar.Speed(25))");
    let mut got = Vec::new();
    let dirs = [
        Vector3::z(),
        Vector3::new(0.5, 0.0, 0.866_025),
        Vector3::new(0.0, -0.5, 0.866_025),
    ];
    for n in &dirs {
        c.ok(&format!("GoTo({})", mm(&(c0 + n * clear))));
        let rep = c.ok(&format!(
            "PtMeas({}, IJK({:.6}, {:.6}, {:.6}))",
            mm(&(c0 + n * big_r)),
            n.x,
            n.y,
            n.z
        ));
        let v = values(&rep[0]);
        got.push(Vector3::new(v[0], v[1], v[2]) * 1e-3);
    }
    // An error: a GoTo out of reach (2500), then ClearAllErrors.
    assert_eq!(c.codes("GoTo(X(0), Y(0), Z(900))"), [2500]);
    c.ok("ClearAllErrors()");
    c.ok("EndSession()");
    drop(c);
    // The next client is served once the last one's session has wound down (and the recording
    // was flushed then).
    let mut next = Client::connect(addr);
    next.ok("StartSession()");
    drop(next);
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    child.wait().unwrap();

    let chunks = chunks(&rrd);
    let mut rows: BTreeMap<String, usize> = BTreeMap::new();
    let mut points: Vec<[f32; 3]> = Vec::new();
    let mut events: Vec<String> = Vec::new();
    for ch in &chunks {
        let e = ch.entity_path().to_string();
        *rows.entry(e.clone()).or_insert(0) += ch.num_rows();
        if e == "/session/point" {
            for batch in ch.iter_component::<rerun::components::Position3D>(
                rerun::Points3D::descriptor_positions().component,
            ) {
                points.extend(batch.iter().map(|p| [p.x(), p.y(), p.z()]));
            }
        }
        if e == "/events" {
            for batch in
                ch.iter_component::<rerun::components::Text>(rerun::TextLog::descriptor_text().component)
            {
                events.extend(batch.iter().map(|t| t.as_str().to_string()));
            }
        }
    }
    // Each PtMeas: its reported centre (f32 in rerun), in order, one row each.
    assert_eq!(rows.get("/session/point"), Some(&dirs.len()), "{rows:?}");
    assert_eq!(points.len(), dirs.len());
    for (p, g) in points.iter().zip(&got) {
        let d = Vector3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2])) - g;
        assert!(d.amax() < 1e-7, "{p:?} vs {g}");
    }
    assert_eq!(rows.get("/session/points"), Some(&dirs.len()), "{rows:?}");
    // The twin's latch of each point, its probe path and its moves.
    assert_eq!(rows.get("/probe/trigger"), Some(&dirs.len()), "{rows:?}");
    assert_eq!(rows.get("/session/probe_path"), Some(&dirs.len()), "{rows:?}");
    // Home, one GoTo per point, the refused GoTo.
    assert_eq!(rows.get("/session/moves"), Some(&(dirs.len() + 2)), "{rows:?}");
    assert!(rows.get("/session/tip").copied().unwrap_or(0) > 100, "{rows:?}");
    assert!(
        rows.get("/machine/effector").copied().unwrap_or(0) > 100,
        "{rows:?}"
    );
    for e in [
        "/artifacts/sphere1",
        "/artifacts/sphere1/stem",
        "/machine/ball/visual_0",
    ] {
        assert!(rows.contains_key(e), "missing {e}: {rows:?}");
    }
    // The events: each PtMeas, the error with its cause, the server's log.
    for k in 1..=dirs.len() {
        assert!(
            events
                .iter()
                .any(|t| t.starts_with(&format!("PtMeas #{k}: centre"))),
            "{events:?}"
        );
    }
    assert!(
        events.iter().any(
            |t| t.starts_with("GoTo (0.000000, 0.000000, 900.000000) mm: ") && t.contains("out of reach")
        ),
        "{events:?}"
    );
    assert!(events.iter().any(|t| t.contains("connected")), "{events:?}");
}
