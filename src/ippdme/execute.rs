//! The executor of a session: the queued commands in order, on the machine.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use nalgebra::Vector3;

use super::command::{Command, Item, PropQuery, Target, ToolRef};
use super::error::{ErrorCode, WireError};
use super::machine::{Machine, MachineError, MoveSample, Probed};
use super::props::WIRE_PER_SI;
use super::response::{Num, Response, list, property};
use super::session::{Core, DEFAULT_REPORT, Queued, State};
use super::syntax::{ResponseTag, Tag};

/// The longest a paced move sleeps before it looks at the abort flag again.
const PACE_SLICE: Duration = Duration::from_millis(10);

/// The wire's answer to a failed move or probe.
fn move_code(e: &MachineError) -> ErrorCode {
    match e {
        MachineError::NotHomed => ErrorCode::UnableToMove,
        MachineError::OutOfReach { .. } => ErrorCode::MachineLimit,
        MachineError::Collision { .. } => ErrorCode::Collision,
        MachineError::NoContact { .. } => ErrorCode::SurfaceNotFound,
        MachineError::NoDirection => ErrorCode::VectorHasNoNorm,
        MachineError::Aborted => ErrorCode::TransactionAborted,
        MachineError::PastOvertravel { .. } => ErrorCode::BadArgument,
        _ => ErrorCode::ErrorProcessingMethod,
    }
}

fn tool_index(st: &State, tool: ToolRef) -> Result<usize, ErrorCode> {
    match tool {
        ToolRef::Active => Ok(st.persistent.active),
        ToolRef::Found => st.found.ok_or(ErrorCode::ToolNotDefined),
    }
}

/// The answer of a GetProp (or GetPropE): the properties as written, with their values.
pub(super) fn get_prop(st: &State, queries: &[PropQuery]) -> Result<String, ErrorCode> {
    let mut parts = Vec::new();
    for q in queries {
        parts.push(match q {
            PropQuery::Param {
                tool,
                block,
                param,
                field,
                written,
            } => {
                let i = tool_index(st, *tool)?;
                let v = st.persistent.params[i].get(*block, *param, *field) * WIRE_PER_SI;
                property(written, &[Num::new(v).ok_or(ErrorCode::ErrorProcessingMethod)?])
            }
            PropQuery::Name { tool, written } => {
                let i = tool_index(st, *tool)?;
                format!("{written}(\"{}\")", st.persistent.tools[i].name)
            }
        });
    }
    Ok(list(&parts))
}

/// The missing coordinates of `t` (mm) from `at` (m): the point in m.
fn fill(t: &Target, at: &Vector3<f64>) -> Vector3<f64> {
    let c = |v: Option<f64>, a: f64| v.map_or(a, |v| v / WIRE_PER_SI);
    Vector3::new(c(t.x, at.x), c(t.y, at.y), c(t.z, at.z))
}

/// A PtMeas report in the session's format.
fn pt_report(items: &[Item], p: &Probed) -> Option<String> {
    let mm = |v: f64| Num::new(v * WIRE_PER_SI);
    let mut parts = Vec::new();
    for i in items {
        parts.push(match i {
            Item::X => property("X", &[mm(p.centre.x)?]),
            Item::Y => property("Y", &[mm(p.centre.y)?]),
            Item::Z => property("Z", &[mm(p.centre.z)?]),
            Item::Ijk => {
                let d = p.direction;
                property("IJK", &[Num::new(d.x)?, Num::new(d.y)?, Num::new(d.z)?])
            }
            Item::Er => property("ER", &[mm(p.radius)?]),
            Item::Q => property("Q", &[Num::new(0.0)?]),
        });
    }
    Some(list(&parts))
}

type Fail = (ErrorCode, Option<String>);

fn fail<T>(code: ErrorCode) -> Result<T, Fail> {
    Err((code, None))
}

impl Core {
    /// Run the queue on `machine` until the client is gone and the queue is empty; the
    /// session ends with the connection.
    pub fn run(&self, machine: &mut dyn Machine) {
        self.state().position = machine.position();
        while let Some(item) = self.pop() {
            match item {
                Queued::Refused { tag, error } => {
                    self.error(tag.into(), error);
                    self.complete(tag);
                }
                Queued::AbortDone { tag } => {
                    if !self.closed() {
                        self.abort.store(false, Ordering::SeqCst);
                    }
                    self.complete(tag);
                }
                Queued::Command {
                    tag,
                    name,
                    command,
                    epoch,
                } => {
                    match self.gate(&command, epoch) {
                        Err(code) => self.error(tag.into(), WireError::new(code, &name)),
                        Ok(()) => self.execute(tag, &name, command, machine),
                    }
                    self.complete(tag);
                }
            }
        }
        let mut st = self.state();
        st.in_session = false;
        st.error = false;
        st.daemon = None;
        st.in_flight.clear();
        drop(st);
        self.abort.store(false, Ordering::SeqCst);
        machine.session_closed();
    }

    fn complete(&self, tag: Tag) {
        self.state().in_flight.remove(&tag);
        self.send(&Response::Done(tag.into()));
    }

    /// Whether the command may run now: the session and error-state rules (§6.2.5, §6.3.1).
    fn gate(&self, c: &Command, epoch: u64) -> Result<(), ErrorCode> {
        if self.closed() {
            return Err(ErrorCode::TransactionAborted);
        }
        let st = self.state();
        if !st.in_session {
            return match c {
                Command::StartSession | Command::EndSession => Ok(()),
                _ => Err(ErrorCode::ProtocolError),
            };
        }
        if st.error {
            if epoch < st.epoch {
                return Err(ErrorCode::TransactionAborted);
            }
            if !matches!(
                c,
                Command::ClearAllErrors | Command::GetXtdErrStatus | Command::EndSession
            ) {
                return Err(ErrorCode::UseClearAllErrors);
            }
        }
        Ok(())
    }

    fn execute(&self, tag: Tag, name: &str, c: Command, m: &mut dyn Machine) {
        let t: ResponseTag = tag.into();
        match self.outcome(t, name, c, m) {
            Ok(data) => {
                if !data.is_empty() && self.abort.load(Ordering::SeqCst) {
                    // §6.3.1.5 (d): no data of a command that an AbortE caught.
                    self.error(t, WireError::new(ErrorCode::TransactionAborted, name));
                } else {
                    for d in data {
                        self.send(&Response::Data(t, d));
                    }
                }
            }
            Err((code, detail)) => {
                if let Some(d) = detail {
                    self.sink.note(&format!("{t} {name}: {d}"));
                }
                self.error(t, WireError::new(code, name));
            }
        }
    }

    /// The data lines of a command, or its error (with what happened, for the log).
    fn outcome(
        &self,
        t: ResponseTag,
        name: &str,
        c: Command,
        m: &mut dyn Machine,
    ) -> Result<Vec<String>, Fail> {
        let mut st = self.state();
        let one = |s: String| Ok(vec![s]);
        match c {
            Command::StartSession => {
                if st.in_session {
                    return fail(ErrorCode::ProtocolError);
                }
                st.in_session = true;
                st.error = false;
                st.report = DEFAULT_REPORT.to_vec();
                st.daemon = None;
                st.found = None;
                Ok(vec![])
            }
            Command::EndSession => {
                st.in_session = false;
                st.error = false;
                st.daemon = None;
                Ok(vec![])
            }
            Command::GetDmeVersion => one("DMEVersion(\"1.4\")".into()),
            Command::GetMachineClass => one("GetMachineClass(CartCMM)".into()),
            Command::IsHomed => one(format!("IsHomed({})", u8::from(m.is_homed()))),
            Command::EnableUser => {
                st.user_enabled = true;
                Ok(vec![])
            }
            Command::DisableUser => {
                st.user_enabled = false;
                Ok(vec![])
            }
            Command::IsUserEnabled => one(format!("IsUserEnabled({})", u8::from(st.user_enabled))),
            Command::GetXtdErrStatus => Ok(vec![
                format!("IsHomed({})", u8::from(m.is_homed())),
                format!("IsUserEnabled({})", u8::from(st.user_enabled)),
            ]),
            Command::ClearAllErrors => {
                st.error = false;
                Ok(vec![])
            }
            Command::EnumTools => Ok(st
                .persistent
                .tools
                .iter()
                .map(|k| format!("\"{}\"", k.name))
                .collect()),
            Command::FindTool(n) => {
                st.found = st.persistent.tools.iter().position(|k| k.name == n);
                st.found
                    .map(|_| vec![])
                    .ok_or((ErrorCode::ToolNotFound, Some(format!("no tool {n:?}"))))
            }
            Command::ChangeTool(n) => {
                let i = find(&st, &n)?;
                let p = &mut st.persistent;
                if i != p.active {
                    p.active = i;
                    p.params[i].reset();
                }
                st.user_enabled = false;
                Ok(vec![])
            }
            Command::GetChangeToolAction(n) => {
                find(&st, &n)?;
                let z = Num::new(0.0).expect("finite");
                one(format!(
                    "ChangeToolAction(Switch, {}, {}, {})",
                    property("X", &[z]),
                    property("Y", &[z]),
                    property("Z", &[z])
                ))
            }
            Command::SetProp(sets) => {
                let mut warnings = 0;
                for s in sets {
                    let i = tool_index(&st, s.tool).map_err(|c| (c, None))?;
                    if st.persistent.params[i]
                        .set(s.block, s.param, s.value / WIRE_PER_SI)
                        .is_err()
                    {
                        warnings += 1;
                    }
                }
                drop(st);
                for _ in 0..warnings {
                    self.error(t, WireError::new(ErrorCode::ArgumentOutOfRange, name));
                }
                Ok(vec![])
            }
            Command::GetProp { queries, .. } => {
                get_prop(&st, &queries).map(|d| vec![d]).map_err(|c| (c, None))
            }
            Command::Get(items) => Self::position_report(&items, &m.position())
                .map(|d| vec![d])
                .ok_or((ErrorCode::ErrorProcessingMethod, None)),
            Command::OnPtMeasReport(items) => {
                st.report = items;
                Ok(vec![])
            }
            Command::StopDaemon(n) => match &st.daemon {
                Some(d) if d.tag == n => {
                    st.daemon = None;
                    Ok(vec![])
                }
                _ => Err((ErrorCode::DaemonDoesNotExist, Some(format!("no daemon E{n:04}")))),
            },
            Command::StopAllDaemons => {
                if st.daemon.take().is_none() {
                    drop(st);
                    self.error(t, WireError::new(ErrorCode::NoDaemonsAreActive, name));
                }
                Ok(vec![])
            }
            Command::Home => {
                drop(st);
                let r = self.moving(m, |m, obs, abort| m.home(obs, abort));
                r.map(|()| vec![]).map_err(|e| {
                    let code = match e {
                        MachineError::Aborted => ErrorCode::TransactionAborted,
                        _ => ErrorCode::ErrorDuringHome,
                    };
                    (code, Some(e.to_string()))
                })
            }
            Command::GoTo(target) => {
                let motion = st.persistent.params[st.persistent.active].goto();
                drop(st);
                let p = fill(&target, &m.commanded());
                let r = self.moving(m, |m, obs, abort| m.goto(&p, motion, obs, abort));
                r.map(|()| vec![])
                    .map_err(|e| (move_code(&e), Some(e.to_string())))
            }
            Command::PtMeas { target, ijk } => {
                let probing = st.persistent.params[st.persistent.active].probing();
                let report = st.report.clone();
                drop(st);
                let nominal = fill(&target, &m.commanded());
                let ijk = ijk.map(Vector3::from);
                let r = self.moving(m, |m, obs, abort| m.ptmeas(&nominal, ijk, &probing, obs, abort));
                match r {
                    Ok(p) => pt_report(&report, &p).map(|d| vec![d]).ok_or((
                        ErrorCode::ErrorProcessingMethod,
                        Some("a measured value is not finite".into()),
                    )),
                    Err(e) => Err((move_code(&e), Some(e.to_string()))),
                }
            }
            Command::AbortE | Command::GetErrStatusE | Command::OnMoveReportE { .. } => {
                unreachable!("event commands run on the fast queue")
            }
        }
    }

    /// Run a move of the machine: samples feed the move daemon and are paced; afterwards the
    /// session knows where the machine stands, and the user is disabled (§6.3.2.4).
    fn moving<T>(
        &self,
        m: &mut dyn Machine,
        f: impl FnOnce(&mut dyn Machine, &mut dyn FnMut(&MoveSample), &AtomicBool) -> Result<T, MachineError>,
    ) -> Result<T, MachineError> {
        let start = Instant::now();
        let base = self.state().clock;
        let mut last = 0.0;
        let result = {
            let mut observer = |s: &MoveSample| {
                last = s.time;
                self.sample(base + s.time, &s.position);
                self.pace(start, s.time);
            };
            f(m, &mut observer, &self.abort)
        };
        let position = m.position();
        let line = {
            let mut st = self.state();
            st.clock = base + last;
            st.position = position;
            st.user_enabled = false;
            let now = st.clock;
            st.daemon.as_mut().and_then(|d| {
                d.due_at_stop(&position).then(|| {
                    d.reported(now, position);
                    (d.tag, Self::position_report(&d.items, &position))
                })
            })
        };
        if let Some((tag, Some(r))) = line {
            self.send(&Response::Data(Tag::Event(tag).into(), r));
        }
        result
    }

    /// A move sample: the daemon's report when one is due.
    fn sample(&self, now: f64, position: &Vector3<f64>) {
        let line = {
            let mut st = self.state();
            st.position = *position;
            st.daemon.as_mut().and_then(|d| {
                d.due(now, position).then(|| {
                    d.reported(now, *position);
                    (d.tag, Self::position_report(&d.items, position))
                })
            })
        };
        if let Some((tag, Some(r))) = line {
            self.send(&Response::Data(Tag::Event(tag).into(), r));
        }
    }

    /// Wait until the wall clock has caught up with simulated time `sim` (s) of a move that
    /// started at `start`, unless aborted.
    fn pace(&self, start: Instant, sim: f64) {
        let scale = self.pacing.time_scale;
        if !(scale > 0.0 && sim.is_finite()) {
            return;
        }
        let target = Duration::from_secs_f64((sim * scale).min(1e6));
        while !self.abort.load(Ordering::SeqCst) {
            let elapsed = start.elapsed();
            if elapsed >= target {
                return;
            }
            std::thread::sleep((target - elapsed).min(PACE_SLICE));
        }
    }
}

fn find(st: &State, name: &str) -> Result<usize, Fail> {
    st.persistent
        .tools
        .iter()
        .position(|k| k.name == name)
        .ok_or((ErrorCode::ToolNotFound, Some(format!("no tool {name:?}"))))
}
