//! A served machine, observed: [`Observed`] wraps any [`Machine`] and tells a
//! [`SessionObserver`] (rerun logging implements it) what the session made it do: every move
//! sample on the session's clock, each move's and each probe's path, each measured point and
//! each failure. The observer also takes the server's log lines ([`SessionObserver::note`]).
//!
//! The session's clock is the machine's time summed over its moves (s): the clock the move
//! daemon reports on; it stands still between commands.

use std::sync::atomic::AtomicBool;
use std::sync::{Arc, Mutex, PoisonError};

use nalgebra::Vector3;

use super::machine::{Machine, MachineError, Motion, MoveSample, Probed, Probing, ToolInfo};
use crate::cycle::CycleObserver;

/// What the machine was doing during a path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PathKind {
    /// Home or GoTo.
    Move,
    /// A PtMeas: the approach, the search, the retract.
    Probe,
}

/// Observer of a served machine (see the module docs). Times are the session's clock (s),
/// positions the tip centre as the machine reports it (m).
pub trait SessionObserver: Send {
    /// A command starts on the machine (`what`: e.g. `GoTo(10.000000, …) mm`).
    fn command(&mut self, _clock: f64, _what: &str) {}
    /// A sample of a move or a probe.
    fn sample(&mut self, _clock: f64, _position: &Vector3<f64>) {}
    /// A move or probe ended (or stopped): the positions it went through, in order.
    fn path(&mut self, _clock: f64, _kind: PathKind, _path: &[Vector3<f64>]) {}
    /// A PtMeas measured `probed` at nominal point `nominal` (m); `index` counts from 1.
    fn measured(&mut self, _clock: f64, _index: usize, _nominal: &Vector3<f64>, _probed: &Probed) {}
    /// A command failed on the machine.
    fn failed(&mut self, _clock: f64, _what: &str, _error: &MachineError) {}
    /// A line of the server's log (connections, protocol errors).
    fn note(&mut self, _text: &str) {}
    /// The client is gone: write out what was gathered.
    fn flush(&mut self) {}
}

/// A session observer shared by the machine and the server's log.
pub type SharedObserver = Arc<Mutex<dyn SessionObserver>>;

/// A machine whose commands a [`SessionObserver`] sees (see the module docs).
pub struct Observed {
    machine: Box<dyn Machine>,
    observer: SharedObserver,
    clock: f64,
    points: usize,
}

impl std::fmt::Debug for Observed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Observed")
            .field("clock", &self.clock)
            .field("points", &self.points)
            .finish_non_exhaustive()
    }
}

fn mm(p: &Vector3<f64>) -> String {
    format!("({:.6}, {:.6}, {:.6}) mm", p.x * 1e3, p.y * 1e3, p.z * 1e3)
}

impl Observed {
    /// `machine`, observed by `observer`.
    pub fn new(machine: Box<dyn Machine>, observer: SharedObserver) -> Self {
        Self {
            machine,
            observer,
            clock: 0.0,
            points: 0,
        }
    }

    fn with<T>(&self, f: impl FnOnce(&mut dyn SessionObserver) -> T) -> T {
        let mut o = self.observer.lock().unwrap_or_else(PoisonError::into_inner);
        f(&mut *o)
    }

    /// Run one move of the machine: its samples to the caller's observer and to the session
    /// observer, its path and its failure afterwards.
    fn observe<T>(
        &mut self,
        what: &str,
        kind: PathKind,
        observer: &mut dyn FnMut(&MoveSample),
        f: impl FnOnce(&mut dyn Machine, &mut dyn FnMut(&MoveSample)) -> Result<T, MachineError>,
    ) -> Result<T, MachineError> {
        let base = self.clock;
        self.with(|o| o.command(base, what));
        let mut path = vec![self.machine.position()];
        let mut last = 0.0;
        let shared = self.observer.clone();
        let result = {
            let mut inner = |s: &MoveSample| {
                last = s.time;
                path.push(s.position);
                shared
                    .lock()
                    .unwrap_or_else(PoisonError::into_inner)
                    .sample(base + s.time, &s.position);
                observer(s);
            };
            f(&mut *self.machine, &mut inner)
        };
        path.push(self.machine.position());
        self.clock = base + last;
        let clock = self.clock;
        self.with(|o| {
            o.path(clock, kind, &path);
            if let Err(e) = &result {
                o.failed(clock, what, e);
            }
        });
        result
    }
}

impl Machine for Observed {
    fn tools(&self) -> Vec<ToolInfo> {
        self.machine.tools()
    }

    fn is_homed(&self) -> bool {
        self.machine.is_homed()
    }

    fn position(&self) -> Vector3<f64> {
        self.machine.position()
    }

    fn commanded(&self) -> Vector3<f64> {
        self.machine.commanded()
    }

    fn home(
        &mut self,
        observer: &mut dyn FnMut(&MoveSample),
        abort: &AtomicBool,
    ) -> Result<(), MachineError> {
        self.observe("Home()", PathKind::Move, observer, |m, obs| m.home(obs, abort))
    }

    fn goto(
        &mut self,
        target: &Vector3<f64>,
        motion: Motion,
        observer: &mut dyn FnMut(&MoveSample),
        abort: &AtomicBool,
    ) -> Result<(), MachineError> {
        let what = format!("GoTo {}", mm(target));
        self.observe(&what, PathKind::Move, observer, |m, obs| {
            m.goto(target, motion, obs, abort)
        })
    }

    fn ptmeas(
        &mut self,
        nominal: &Vector3<f64>,
        ijk: Option<Vector3<f64>>,
        params: &Probing,
        observer: &mut dyn FnMut(&MoveSample),
        abort: &AtomicBool,
    ) -> Result<Probed, MachineError> {
        let what = format!("PtMeas #{} at {}", self.points + 1, mm(nominal));
        let r = self.observe(&what, PathKind::Probe, observer, |m, obs| {
            m.ptmeas(nominal, ijk, params, obs, abort)
        });
        if let Ok(p) = &r {
            self.points += 1;
            let (clock, index) = (self.clock, self.points);
            self.with(|o| o.measured(clock, index, nominal, p));
        }
        r
    }

    fn set_twin_observer(&mut self, observer: Box<dyn CycleObserver + Send>) {
        self.machine.set_twin_observer(observer);
    }

    fn session_closed(&mut self) {
        self.machine.session_closed();
        self.with(|o| o.flush());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ippdme::machine::probing_direction;

    /// A machine that moves in one sample to its target and probes at a fixed depth.
    struct Toy {
        at: Vector3<f64>,
    }

    impl Machine for Toy {
        fn tools(&self) -> Vec<ToolInfo> {
            vec![]
        }
        fn is_homed(&self) -> bool {
            true
        }
        fn position(&self) -> Vector3<f64> {
            self.at
        }
        fn commanded(&self) -> Vector3<f64> {
            self.at
        }
        fn home(&mut self, _: &mut dyn FnMut(&MoveSample), _: &AtomicBool) -> Result<(), MachineError> {
            Err(MachineError::NotHomed)
        }
        fn goto(
            &mut self,
            target: &Vector3<f64>,
            _: Motion,
            obs: &mut dyn FnMut(&MoveSample),
            _: &AtomicBool,
        ) -> Result<(), MachineError> {
            self.at = *target;
            obs(&MoveSample {
                time: 2.0,
                position: *target,
            });
            Ok(())
        }
        fn ptmeas(
            &mut self,
            nominal: &Vector3<f64>,
            ijk: Option<Vector3<f64>>,
            _: &Probing,
            obs: &mut dyn FnMut(&MoveSample),
            _: &AtomicBool,
        ) -> Result<Probed, MachineError> {
            let d = probing_direction(nominal, ijk, &self.at)?;
            obs(&MoveSample {
                time: 0.5,
                position: *nominal,
            });
            Ok(Probed {
                centre: nominal + d * 1e-3,
                direction: d,
                radius: 1e-3,
            })
        }
    }

    #[derive(Default)]
    struct Log {
        lines: Vec<String>,
    }

    impl SessionObserver for Log {
        fn sample(&mut self, clock: f64, p: &Vector3<f64>) {
            self.lines.push(format!("sample {clock} {}", p.x));
        }
        fn path(&mut self, clock: f64, kind: PathKind, path: &[Vector3<f64>]) {
            self.lines.push(format!("path {clock} {kind:?} {}", path.len()));
        }
        fn measured(&mut self, clock: f64, index: usize, _: &Vector3<f64>, p: &Probed) {
            self.lines
                .push(format!("measured {clock} #{index} {}", p.centre.z));
        }
        fn failed(&mut self, clock: f64, what: &str, e: &MachineError) {
            self.lines.push(format!("failed {clock} {what}: {e}"));
        }
        fn flush(&mut self) {
            self.lines.push("flush".into());
        }
    }

    /// The observer sees each sample on the session's clock (the moves' times summed), each
    /// path with its start and end, each point numbered, each failure; the caller's observer
    /// still gets every sample.
    #[test]
    fn the_observer_sees_the_session_on_its_clock() {
        let log = Arc::new(Mutex::new(Log::default()));
        let mut m = Observed::new(Box::new(Toy { at: Vector3::zeros() }), log.clone());
        let abort = AtomicBool::new(false);
        let mut seen = 0;
        let motion = Motion {
            speed: 1.0,
            accel: 1.0,
        };
        m.goto(&Vector3::new(1.0, 0.0, 0.0), motion, &mut |_| seen += 1, &abort)
            .unwrap();
        let probing = Probing {
            approach: 1e-3,
            search: 1e-3,
            retract: 1e-3,
            probing: motion,
            positioning: motion,
        };
        let p = m
            .ptmeas(
                &Vector3::new(1.0, 0.0, 0.0),
                Some(Vector3::z()),
                &probing,
                &mut |_| seen += 1,
                &abort,
            )
            .unwrap();
        assert_eq!(p.centre.z, 1e-3);
        assert_eq!(
            m.ptmeas(
                &Vector3::new(1.0, 0.0, 0.0),
                None,
                &probing,
                &mut |_| seen += 1,
                &abort
            ),
            Err(MachineError::NoDirection)
        );
        assert!(m.home(&mut |_| seen += 1, &abort).is_err());
        m.session_closed();
        assert_eq!(seen, 2);
        let lines = log.lock().unwrap().lines.clone();
        assert_eq!(
            lines,
            [
                "sample 2 1",
                "path 2 Move 3",
                "sample 2.5 1",
                "path 2.5 Probe 3",
                "measured 2.5 #1 0.001",
                "path 2.5 Probe 2",
                "failed 2.5 PtMeas #2 at (1000.000000, 0.000000, 0.000000) mm: no probing direction: the nominal point is where the machine stands",
                "path 2.5 Move 2",
                "failed 2.5 Home(): the machine is not homed",
                "flush",
            ]
        );
    }
}
