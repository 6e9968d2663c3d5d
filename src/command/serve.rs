//! `pcmm serve`: the scenario's machine served over I++ DME (docs/ippdme.md), its session
//! logged to rerun when asked (the moves, the probe's paths, each PtMeas, errors as events).

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};

use super::CommandError;
use crate::ippdme::server::Log;
use crate::ippdme::{Observed, Pacing, Server, SessionObserver, prepare};
use crate::report::{Console, FileUse, check_writes};
use crate::viz::{Recorder, SessionRecorder, Target, ViewerLayout};

/// What to serve, and how.
#[derive(Debug, Clone)]
pub struct ServeRequest {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The address to listen on (port 0: any free port).
    pub listen: String,
    /// A run's results.json whose identified model the machine reports through.
    pub calibration: Option<PathBuf>,
    /// The case of `calibration` (default: its first).
    pub case: Option<String>,
    /// Wall seconds per simulated second of the machine's moves (0: no waiting).
    pub time_scale: f64,
    /// Where to log the sessions (none: nothing is logged).
    pub viz: Option<Target>,
}

/// Serve `req`'s machine until the process ends: the address on `console`'s first line (then
/// flushed), the notes on its stderr; `log` gets a line per connection and per error (and the
/// recording, if there is one, as events). A recording is flushed whenever a client leaves.
pub fn serve(req: &ServeRequest, console: &mut Console, log: Log) -> Result<(), CommandError> {
    if !(req.time_scale.is_finite() && req.time_scale >= 0.0) {
        return Err(CommandError::Option {
            name: "--time-scale",
            expected: "a number ≥ 0",
            value: req.time_scale,
        });
    }
    let prepared = prepare(&req.scenario, req.calibration.as_deref(), req.case.as_deref())?;
    // Never the recording over a file the server reads (the scenario, its machine, the
    // calibration), checked before the server listens.
    if let Some(Target::File(rrd)) = &req.viz {
        let mut inputs = vec![FileUse::new("the scenario", &req.scenario)];
        let urdf = prepared.scenario.twin.urdf.file();
        inputs.extend(urdf.map(|u| FileUse::new("the machine description", u)));
        inputs.extend(req.calibration.iter().map(|c| FileUse::new("the calibration", c)));
        check_writes(&inputs, &[FileUse::new("--rrd", rrd)])?;
    }
    let server = Server::bind(&req.listen).map_err(|source| CommandError::Listen {
        addr: req.listen.clone(),
        source,
    })?;
    let addr = server.local_addr().map_err(|source| CommandError::Listen {
        addr: req.listen.clone(),
        source,
    })?;
    console.line(&addr.to_string());
    console.flush();
    console.note(&format!(
        "pcmm serve: I++ DME 1.4 on {addr}, scenario {}",
        req.scenario.display()
    ));
    for n in &prepared.notes {
        console.note(&format!("  note: {n}"));
    }
    let pacing = Pacing {
        time_scale: req.time_scale,
    };
    let physics = prepared.scenario.mode == crate::scenario::Mode::Physics;
    let (machine, log): (Box<dyn crate::ippdme::Machine>, Log) = match &req.viz {
        None => (prepared.machine, log),
        Some(target) => {
            let s = &prepared.scenario;
            let mut rec = Recorder::open(
                target,
                &format!("{} (served)", s.name),
                &ViewerLayout::of(s, physics),
            )?;
            match &prepared.mechanism {
                Some(m) => rec.log_machine(m)?,
                None => console.note("warning: the machine is not drawn: its URDF cannot be read"),
            }
            rec.log_artifacts(s)?;
            if let Target::File(p) = target {
                console.note(&format!("  note: logging the sessions to {}", p.display()));
            }
            let mut machine = prepared.machine;
            if physics {
                machine.set_twin_observer(Box::new(rec.twin_recorder()));
            }
            let observer: Arc<Mutex<SessionRecorder>> =
                Arc::new(Mutex::new(SessionRecorder::new(rec, !physics)));
            let noted = observer.clone();
            let log: Log = Arc::new(move |line: &str| {
                log(line);
                noted.lock().unwrap_or_else(PoisonError::into_inner).note(line);
            });
            (Box::new(Observed::new(machine, observer)), log)
        }
    };
    server
        .run(machine, pacing, log)
        .map_err(|source| CommandError::Listen {
            addr: addr.to_string(),
            source,
        })
}
