//! One client's session (§6.2, §6.3.1): the transaction model, the error state and the two
//! queues, without sockets. A reader thread hands every line to [`Core::receive`]; an executor
//! thread runs [`Core::run`] with the machine. Responses go to a [`Sink`].
//!
//! - Every command with a command tag is acknowledged (`&`) as soon as it is read and queued;
//!   the executor runs the queue in order and completes each (`%`), so that responses keep the
//!   order of the commands.
//! - Event commands (tags `E0001`–`E9999`: AbortE, GetErrStatusE, GetPropE, OnMoveReportE)
//!   bypass the queue and run at once on the reader's thread.
//! - An error of severity 2 or more puts the session into its error state: the commands that
//!   were pending then get 0006, the ones sent after it 0514, until ClearAllErrors (each queued
//!   command carries the error count of when it came, its *epoch*).
//! - AbortE raises the abort flag (the executing move stops), puts the session into its error
//!   state and completes after the aborted command and every pending one have had their 0006.
//! - A tag is in use from its command's `&` to its `%` (and an event tag for as long as its
//!   daemon runs): a command reusing one gets 0001 on `E0000`.
//! - The queue holds [`QUEUE_CAPACITY`] commands: one more is refused with 0000 (no `&`).

use std::collections::{HashSet, VecDeque};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};

use nalgebra::Vector3;

use super::command::{Command, CommandError, Item, type_command};
use super::daemon::MoveDaemon;
use super::error::{ErrorCode, WireError};
use super::machine::ToolInfo;
use super::props::{ToolParams, WIRE_PER_SI};
use super::response::{Num, Response};
use super::syntax::{ResponseTag, Tag, parse_line};

/// Most commands waiting in the queue.
pub const QUEUE_CAPACITY: usize = 1024;

/// Where response lines go.
pub trait Sink: Send + Sync {
    /// Send one line (without its CR LF). `false` when the client is gone.
    fn send(&self, line: &str) -> bool;

    /// What went wrong, in words, for the server's log (the wire carries only codes).
    fn note(&self, _text: &str) {}
}

/// How simulated time is paced against the wall clock: the machine's results never depend on
/// it, only when they are sent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pacing {
    /// Wall seconds per simulated second (1: real time; 0: as fast as it computes).
    pub time_scale: f64,
}

/// What outlives a session and a connection (§9.4): the tools' parameters and the active tool.
#[derive(Debug, Clone, PartialEq)]
pub struct Persistent {
    pub(super) tools: Vec<ToolInfo>,
    pub(super) params: Vec<ToolParams>,
    pub(super) active: usize,
}

impl Persistent {
    /// The machine's tools at their defaults, the first one active.
    #[must_use]
    pub fn new(tools: Vec<ToolInfo>) -> Self {
        let params = tools.iter().map(ToolParams::new).collect();
        Self {
            tools,
            params,
            active: 0,
        }
    }
}

/// A queued transaction.
#[derive(Debug)]
pub(super) enum Queued {
    /// A command to run.
    Command {
        tag: Tag,
        name: String,
        command: Command,
        epoch: u64,
    },
    /// An acknowledged line that gets only its error and `%`.
    Refused { tag: Tag, error: WireError },
    /// The completion of an AbortE, after the aborted commands.
    AbortDone { tag: Tag },
}

pub(super) struct State {
    pub(super) persistent: Persistent,
    pub(super) in_session: bool,
    pub(super) error: bool,
    /// How many times the session entered its error state.
    pub(super) epoch: u64,
    pub(super) user_enabled: bool,
    pub(super) report: Vec<Item>,
    pub(super) daemon: Option<MoveDaemon>,
    pub(super) found: Option<usize>,
    pub(super) in_flight: HashSet<Tag>,
    /// The machine's simulated time over all moves (s).
    pub(super) clock: f64,
    /// The last position the executor saw (m).
    pub(super) position: Vector3<f64>,
}

struct Queue {
    items: VecDeque<Queued>,
    closed: bool,
}

/// One connection's session (see the module docs).
pub struct Core {
    pub(super) sink: Arc<dyn Sink>,
    pub(super) state: Mutex<State>,
    queue: Mutex<Queue>,
    ready: Condvar,
    pub(super) abort: AtomicBool,
    pub(super) pacing: Pacing,
}

/// The report format a session starts with (§6.3.1.1).
pub const DEFAULT_REPORT: [Item; 3] = [Item::X, Item::Y, Item::Z];

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic elsewhere must not take the server down with it: the data stays usable.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Core {
    /// A session over `persistent` (from the previous session, or the machine's tools).
    #[must_use]
    pub fn new(persistent: Persistent, sink: Arc<dyn Sink>, pacing: Pacing) -> Self {
        Self {
            sink,
            state: Mutex::new(State {
                persistent,
                in_session: false,
                error: false,
                epoch: 0,
                user_enabled: false,
                report: DEFAULT_REPORT.to_vec(),
                daemon: None,
                found: None,
                in_flight: HashSet::new(),
                clock: 0.0,
                position: Vector3::zeros(),
            }),
            queue: Mutex::new(Queue {
                items: VecDeque::new(),
                closed: false,
            }),
            ready: Condvar::new(),
            abort: AtomicBool::new(false),
            pacing,
        }
    }

    /// What the next session starts from.
    #[must_use]
    pub fn persistent(&self) -> Persistent {
        lock(&self.state).persistent.clone()
    }

    pub(super) fn state(&self) -> MutexGuard<'_, State> {
        lock(&self.state)
    }

    pub(super) fn send(&self, r: &Response) {
        self.sink.send(&r.to_string());
    }

    /// Send an error; a severe one puts the session into its error state.
    pub(super) fn error(&self, tag: ResponseTag, e: WireError) {
        let sev = e.code.severity();
        if sev.is_severe() {
            let mut st = self.state();
            if !st.error {
                st.error = true;
                st.epoch += 1;
            }
        }
        self.send(&Response::Error(tag, sev, e));
    }

    /// Whether the client is gone.
    pub(super) fn closed(&self) -> bool {
        lock(&self.queue).closed
    }

    /// The client is gone: stop what runs and let the executor finish.
    pub fn close(&self) {
        self.abort.store(true, Ordering::SeqCst);
        lock(&self.queue).closed = true;
        self.ready.notify_all();
    }

    /// Queue `item`; with `ack`, acknowledge it first, under the queue's lock (so that the `&`
    /// precedes whatever the executor sends for it). `false` when the queue is full (nothing
    /// sent); `bounded: false` for the AbortE completion, which is never refused.
    fn enqueue(&self, item: Queued, ack: Option<Tag>, bounded: bool) -> bool {
        let mut q = lock(&self.queue);
        if bounded && q.items.len() >= QUEUE_CAPACITY {
            return false;
        }
        if let Some(t) = ack {
            self.send(&Response::Ack(t.into()));
        }
        q.items.push_back(item);
        drop(q);
        self.ready.notify_all();
        true
    }

    /// The next queued item; `None` when the connection is closed and the queue empty.
    pub(super) fn pop(&self) -> Option<Queued> {
        let mut q = lock(&self.queue);
        loop {
            if let Some(item) = q.items.pop_front() {
                return Some(item);
            }
            if q.closed {
                return None;
            }
            q = self
                .ready
                .wait(q)
                .unwrap_or_else(std::sync::PoisonError::into_inner);
        }
    }

    /// A line over the length limit (its first bytes): refused with 0000.
    pub fn overlong(&self, prefix: &[u8]) {
        let tag = prefix.get(..5).and_then(Tag::parse);
        self.sink.note("a line over 65 536 characters was discarded");
        self.refuse(tag, WireError::new(ErrorCode::BufferFull, "ReadLine"));
    }

    /// Refuse without accepting: the error and, when the tag is valid and free, its `%` (no
    /// `&`); on E0000 otherwise.
    fn refuse(&self, tag: Option<Tag>, e: WireError) {
        let free = tag.filter(|t| !self.state().in_flight.contains(t));
        match free {
            Some(t) => {
                self.error(t.into(), e);
                self.send(&Response::Done(t.into()));
            }
            None => self.error(ResponseTag::Server, e),
        }
    }

    /// One line from the client (without its CR LF).
    pub fn receive(&self, bytes: &[u8]) {
        let line = match parse_line(bytes) {
            Ok(l) => l,
            Err(e) => {
                self.sink.note(&format!(
                    "{}: {}",
                    String::from_utf8_lossy(&bytes[..bytes.len().min(80)]),
                    e.detail
                ));
                let method = e.method.as_deref().unwrap_or("CommandLine");
                let err = WireError::new(e.code, method);
                match e.tag {
                    None => self.error(ResponseTag::Server, err),
                    Some(tag) => self.accept_refused(tag, method, err),
                }
                return;
            }
        };
        let typed = type_command(&line);
        if let Err(CommandError { detail, .. }) = &typed {
            self.sink.note(&format!("{line}: {detail}"));
        }
        let typed = typed.map_err(|e| WireError::new(e.code, &line.name));
        match (line.tag, typed) {
            (tag @ Tag::Event(_), typed) => {
                if self.reused(tag, &line.name) {
                    return;
                }
                self.send(&Response::Ack(tag.into()));
                match typed {
                    Err(e) => {
                        self.error(tag.into(), e);
                        self.done_fast(tag);
                    }
                    Ok(c) => self.fast(tag, &line.name, c),
                }
            }
            (tag @ Tag::Command(_), Err(e)) => self.accept_refused(tag, &line.name, e),
            (tag @ Tag::Command(_), Ok(command)) => {
                if self.reused(tag, &line.name) {
                    return;
                }

                let epoch = self.state().epoch;
                let item = Queued::Command {
                    tag,
                    name: line.name.clone(),
                    command,
                    epoch,
                };
                self.accept(tag, &line.name, item);
            }
        }
    }

    /// A tag already in use: 0001 on E0000 (an event tag's line, sent at once); otherwise the
    /// tag is taken.
    fn reused(&self, tag: Tag, method: &str) -> bool {
        let mut st = self.state();
        let daemon = matches!((tag, &st.daemon), (Tag::Event(n), Some(d)) if d.tag == n);
        if !(st.in_flight.contains(&tag) || daemon) {
            st.in_flight.insert(tag);
            return false;
        }
        drop(st);
        self.sink
            .note(&format!("{tag} is still in use by a transaction or a daemon"));
        self.error(ResponseTag::Server, WireError::new(ErrorCode::IllegalTag, method));
        true
    }

    /// Queue a command-tag transaction whose tag `reused` took: acknowledged, or refused with
    /// 0000 when the queue is full.
    fn accept(&self, tag: Tag, method: &str, item: Queued) {
        if !self.enqueue(item, Some(tag), true) {
            self.state().in_flight.remove(&tag);
            self.sink
                .note(&format!("{tag}: the queue is full ({QUEUE_CAPACITY} commands)"));
            self.refuse(Some(tag), WireError::new(ErrorCode::BufferFull, method));
        }
    }

    /// A line with a valid tag that gets only an error: acknowledged, then its error and `%`
    /// (at once for an event tag, in the queue's order for a command tag).
    fn accept_refused(&self, tag: Tag, method: &str, error: WireError) {
        if self.reused(tag, method) {
            return;
        }
        match tag {
            Tag::Event(_) => {
                self.send(&Response::Ack(tag.into()));
                self.error(tag.into(), error);
                self.done_fast(tag);
            }
            Tag::Command(_) => self.accept(tag, method, Queued::Refused { tag, error }),
        }
    }

    /// The `%` of a fast command, and its tag free again.
    fn done_fast(&self, tag: Tag) {
        self.state().in_flight.remove(&tag);
        self.send(&Response::Done(tag.into()));
    }

    /// An event command, at once.
    fn fast(&self, tag: Tag, name: &str, c: Command) {
        let t: ResponseTag = tag.into();
        let mut st = self.state();
        if !st.in_session {
            drop(st);
            self.error(t, WireError::new(ErrorCode::ProtocolError, name));
            return self.done_fast(tag);
        }
        match c {
            Command::AbortE => {
                self.abort.store(true, Ordering::SeqCst);
                if !st.error {
                    st.error = true;
                    st.epoch += 1;
                }
                drop(st);
                self.enqueue(Queued::AbortDone { tag }, None, false);
            }
            Command::GetErrStatusE => {
                let e = u8::from(st.error);
                drop(st);
                self.send(&Response::Data(t, format!("ErrStatus({e})")));
                self.done_fast(tag);
            }
            _ if st.error => {
                drop(st);
                self.error(t, WireError::new(ErrorCode::UseClearAllErrors, name));
                self.done_fast(tag);
            }
            Command::GetProp { queries, .. } => {
                let r = super::execute::get_prop(&st, &queries);
                drop(st);
                match r {
                    Ok(d) => self.send(&Response::Data(t, d)),
                    Err(code) => self.error(t, WireError::new(code, name)),
                }
                self.done_fast(tag);
            }
            Command::OnMoveReportE { time, dis, items } => {
                if st.daemon.is_some() {
                    drop(st);
                    self.error(t, WireError::new(ErrorCode::DaemonAlreadyExists, name));
                    return self.done_fast(tag);
                }
                let Tag::Event(n) = tag else {
                    unreachable!("typed: OnMoveReportE has an event tag")
                };
                let d = MoveDaemon::new(
                    n,
                    time,
                    dis.map(|d| d / WIRE_PER_SI),
                    items,
                    st.clock,
                    st.position,
                );
                let clamped = time.is_some_and(|t| t < super::daemon::MIN_INTERVAL);
                st.daemon = Some(d);
                drop(st);
                if clamped {
                    self.error(t, WireError::new(ErrorCode::ArgumentOutOfRange, name));
                }
                // From now on the daemon holds the tag.
                self.done_fast(tag);
            }
            other => unreachable!("not an event command: {other:?}"),
        }
    }

    /// The values of `items` at `position` (m) for a report: `X(x), Y(y), Z(z)` in mm.
    pub(super) fn position_report(items: &[Item], position: &Vector3<f64>) -> Option<String> {
        let mut parts = Vec::new();
        for i in items {
            let v = match i {
                Item::X => position.x,
                Item::Y => position.y,
                Item::Z => position.z,
                _ => continue,
            };
            parts.push(super::response::property(i.name(), &[Num::new(v * WIRE_PER_SI)?]));
        }
        Some(super::response::list(&parts))
    }
}
