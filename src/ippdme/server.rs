//! The TCP server (§9.2, §9.3): one client at a time on a listening socket; a reader that
//! splits the byte stream into CR LF lines and keeps reading while a command executes, an
//! executor on the machine, a writer that sends each response line whole. The I/O edge of
//! the module.

use std::io::{self, Read, Write};
use std::net::{Shutdown, SocketAddr, TcpListener, TcpStream, ToSocketAddrs};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use super::error::{ErrorCode, WireError};
use super::machine::Machine;
use super::response::Response;
use super::session::{Core, Pacing, Persistent, Sink};
use super::syntax::{MAX_LINE, ResponseTag};

/// A client that does not read its responses for this long is disconnected.
pub const WRITE_TIMEOUT: Duration = Duration::from_secs(30);

/// How long (× 10 ms) a new connection waits for the previous client's session to wind down
/// before it is refused.
const GRACE_POLLS: usize = 50;

/// What a second client gets before it is disconnected.
#[must_use]
pub fn busy_line() -> String {
    let e = WireError::new(ErrorCode::ProtocolError, "OneClientAtATime");
    Response::Error(ResponseTag::Server, e.code.severity(), e).to_string()
}

/// The server's log: one line of text per event.
pub type Log = Arc<dyn Fn(&str) + Send + Sync>;

/// A listening I++ DME server.
pub struct Server {
    listener: TcpListener,
    stop: Arc<AtomicBool>,
}

/// Stops a running [`Server::run`] from another thread.
#[derive(Clone)]
pub struct StopHandle {
    addr: SocketAddr,
    stop: Arc<AtomicBool>,
}

impl StopHandle {
    /// Stop accepting; the present client, if any, is served to its end.
    pub fn stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
        // Wake the blocking accept.
        let _ = TcpStream::connect_timeout(&self.addr, Duration::from_secs(1));
    }
}

impl Server {
    /// Listen on `addr` (port 0: any free port).
    pub fn bind(addr: impl ToSocketAddrs) -> io::Result<Self> {
        Ok(Self {
            listener: TcpListener::bind(addr)?,
            stop: Arc::new(AtomicBool::new(false)),
        })
    }

    /// The address it listens on.
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.listener.local_addr()
    }

    /// A handle to stop it.
    pub fn stop_handle(&self) -> io::Result<StopHandle> {
        Ok(StopHandle {
            addr: self.local_addr()?,
            stop: self.stop.clone(),
        })
    }

    /// Serve `machine` to one client after the other until stopped.
    pub fn run(self, machine: Box<dyn Machine>, pacing: Pacing, log: Log) -> io::Result<()> {
        let persistent = Arc::new(Mutex::new(Persistent::new(machine.tools())));
        let machine = Arc::new(Mutex::new(machine));
        let busy = Arc::new(AtomicBool::new(false));
        let mut worker: Option<std::thread::JoinHandle<()>> = None;
        for stream in self.listener.incoming() {
            if self.stop.load(Ordering::SeqCst) {
                break;
            }
            let stream = match stream {
                Ok(s) => s,
                Err(e) => {
                    log(&format!("accept: {e}"));
                    continue;
                }
            };
            let peer = stream.peer_addr().map_or_else(|_| "?".into(), |a| a.to_string());
            // A client that has just left may still be winding down: a moment's grace.
            for _ in 0..GRACE_POLLS {
                if !busy.load(Ordering::SeqCst) {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            if busy.swap(true, Ordering::SeqCst) {
                log(&format!("{peer}: refused, a client is connected"));
                refuse(stream);
                continue;
            }
            if let Some(w) = worker.take() {
                let _ = w.join();
            }
            log(&format!("{peer}: connected"));
            let (machine, persistent, busy, log) =
                (machine.clone(), persistent.clone(), busy.clone(), log.clone());
            worker = Some(std::thread::spawn(move || {
                serve_client(stream, &machine, &persistent, pacing, &log);
                log(&format!("{peer}: disconnected"));
                busy.store(false, Ordering::SeqCst);
            }));
        }
        if let Some(w) = worker {
            let _ = w.join();
        }
        Ok(())
    }
}

fn refuse(mut stream: TcpStream) {
    let _ = stream.set_write_timeout(Some(Duration::from_secs(1)));
    let _ = stream.write_all(format!("{}\r\n", busy_line()).as_bytes());
    let _ = stream.shutdown(Shutdown::Both);
}

/// Response lines to the socket, each whole; a failed write ends the connection.
struct LineWriter {
    stream: Mutex<TcpStream>,
    alive: AtomicBool,
    log: Log,
}

impl Sink for LineWriter {
    fn send(&self, line: &str) -> bool {
        if !self.alive.load(Ordering::SeqCst) {
            return false;
        }
        let mut s = self
            .stream
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let ok = s.write_all(format!("{line}\r\n").as_bytes()).is_ok();
        if !ok {
            self.alive.store(false, Ordering::SeqCst);
            let _ = s.shutdown(Shutdown::Both);
        }
        ok
    }

    fn note(&self, text: &str) {
        (self.log)(text);
    }
}

fn serve_client(
    stream: TcpStream,
    machine: &Mutex<Box<dyn Machine>>,
    persistent: &Mutex<Persistent>,
    pacing: Pacing,
    log: &Log,
) {
    let _ = stream.set_nodelay(true);
    let _ = stream.set_write_timeout(Some(WRITE_TIMEOUT));
    let Ok(write) = stream.try_clone() else {
        return;
    };
    let sink = Arc::new(LineWriter {
        stream: Mutex::new(write),
        alive: AtomicBool::new(true),
        log: log.clone(),
    });
    let start = persistent
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .clone();
    let core = Core::new(start, sink, pacing);
    std::thread::scope(|s| {
        s.spawn(|| {
            let mut m = machine.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
            core.run(&mut **m);
        });
        read_lines(stream, &core);
        core.close();
    });
    *persistent
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = core.persistent();
}

/// Split the client's bytes into lines at CR LF and hand each to the session; a line over
/// [`MAX_LINE`] is dropped as it comes (memory stays bounded) and refused once its end arrives.
fn read_lines(mut stream: TcpStream, core: &Core) {
    let mut buf: Vec<u8> = Vec::with_capacity(8192);
    let mut chunk = [0u8; 8192];
    // The first bytes of a line being dropped.
    let mut dropping: Option<Vec<u8>> = None;
    // Bytes of `buf` already searched for a CR LF (all but the last, which may be its CR).
    let mut scanned = 0;
    loop {
        let n = match stream.read(&mut chunk) {
            Ok(0) | Err(_) => return,
            Ok(n) => n,
        };
        buf.extend_from_slice(&chunk[..n]);
        let mut start = 0;
        let mut from = scanned;
        while let Some(i) = find_crlf(&buf[from..]) {
            let end = from + i;
            let line = &buf[start..end];
            match dropping.take() {
                Some(prefix) => core.overlong(&prefix),
                None if line.len() > MAX_LINE => core.overlong(line),
                None => core.receive(line),
            }
            start = end + 2;
            from = start;
        }
        buf.drain(..start);
        if buf.len() > MAX_LINE + 1 {
            if dropping.is_none() {
                dropping = Some(buf[..5].to_vec());
            }
            // Keep a trailing CR: its LF may come next.
            let keep = usize::from(buf.last() == Some(&b'\r'));
            buf.drain(..buf.len() - keep);
        }
        scanned = buf.len().saturating_sub(1);
    }
}

fn find_crlf(b: &[u8]) -> Option<usize> {
    b.windows(2).position(|w| w == b"\r\n")
}
