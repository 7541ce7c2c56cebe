//! Plugins out of process: each request (describe a library, or compute its G) runs in a
//! fresh worker, the `synergy` binary re-executed as `synergy __plugin-worker FILE`, which
//! loads the one library ([`super::library`]), answers one JSON line on its stdout and exits.
//!
//! The host writes the request to the worker's stdin and waits for it with a time limit and a
//! cancel flag. A worker that dies by a signal (`abort()`, a segfault, `panic = "abort"`),
//! exits without answering, or runs past the limit (it is killed) becomes a [`Fault`] naming
//! the cause; the workbench goes on. The worker points its own stdout at stderr before it loads
//! the library, so a plugin that prints cannot corrupt the answer. Floats in answers travel as
//! their bit patterns, so NaN and infinities arrive as the plugin returned them.

use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};
use synergy_plugin_api::{DatasetView, ParamKind, ParamSpec};

use super::library;

/// The hidden subcommand that runs a worker.
pub const WORKER_COMMAND: &str = "__plugin-worker";

/// Default time limit of one plugin request (describe or compute G).
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(30);

static TIMEOUT_MS: AtomicU64 = AtomicU64::new(30_000);
static WORKER: OnceLock<PathBuf> = OnceLock::new();

/// Set the time limit of every plugin request from now on (`--plugin-timeout`).
pub fn set_timeout(limit: Duration) {
    TIMEOUT_MS.store(limit.as_millis().max(1) as u64, Ordering::Relaxed);
}

/// The time limit of a plugin request.
pub fn timeout() -> Duration {
    Duration::from_millis(TIMEOUT_MS.load(Ordering::Relaxed))
}

/// Use this executable as the worker (for hosts that are not the `synergy` binary, such as
/// test harnesses); the first call wins.
pub fn set_worker_binary(path: PathBuf) {
    let _ = WORKER.set(path);
}

/// The worker executable: as set, else `$SYNERGY_PLUGIN_WORKER`, else this process' own
/// binary when it is `synergy`, else a `synergy` beside it or one folder up (cargo's
/// `target/<profile>/deps/` test binaries).
fn worker_binary() -> Result<PathBuf, String> {
    if let Some(p) = WORKER.get() {
        return Ok(p.clone());
    }
    if let Some(p) = std::env::var_os("SYNERGY_PLUGIN_WORKER") {
        return Ok(PathBuf::from(p));
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find this program: {e}"))?;
    // A binary rebuilt while this one runs: Linux names the old file "… (deleted)"; the new one
    // at the same path speaks the same protocol.
    let exe = match exe.to_str().and_then(|s| s.strip_suffix(" (deleted)")) {
        Some(path) => PathBuf::from(path),
        None => exe,
    };
    if exe.file_stem().is_some_and(|s| s == "synergy") {
        return Ok(exe);
    }
    let dir = exe.parent().map(Path::to_path_buf).unwrap_or_default();
    for candidate in [dir.join("synergy"), dir.join("..").join("synergy")] {
        if candidate.is_file() {
            return Ok(candidate);
        }
    }
    Err(format!(
        "no synergy binary to run plugin workers beside {}",
        exe.display()
    ))
}

/// A parameter as the protocol carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamInfo {
    name: String,
    integer: bool,
    default: f64,
    min: f64,
    max: f64,
    help: String,
}

impl ParamInfo {
    fn of(p: &ParamSpec) -> Self {
        Self {
            name: p.name.to_string(),
            integer: p.kind == ParamKind::Integer,
            default: p.default,
            min: p.min,
            max: p.max,
            help: p.help.to_string(),
        }
    }

    /// Back to the ABI type the host's parameter checks use.
    pub fn spec(&self) -> ParamSpec {
        ParamSpec {
            name: self.name.as_str().into(),
            kind: if self.integer {
                ParamKind::Integer
            } else {
                ParamKind::Float
            },
            default: self.default,
            min: self.min,
            max: self.max,
            help: self.help.as_str().into(),
        }
    }
}

/// What a library says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Description {
    /// `--metric NAME`.
    pub name: String,
    /// The plugin's own version.
    pub version: String,
    /// What it computes.
    pub description: String,
    /// Its parameters.
    pub params: Vec<ParamInfo>,
}

/// The dataset as a worker receives it (see [`DatasetView`]).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DatasetMessage {
    pub n: usize,
    pub d: usize,
    pub values: Vec<f64>,
    pub degrees: Vec<f64>,
    pub objects: Vec<u8>,
    pub grasp_types: Vec<u8>,
    pub object_names: Vec<String>,
    pub joint_names: Vec<String>,
}

/// A request to a worker.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Request {
    /// Load and describe the library.
    Describe,
    /// Load it and compute G.
    Compute {
        /// Latent size.
        dz: usize,
        /// Parameter values, by name.
        params: Vec<(String, f64)>,
        /// The dataset.
        data: DatasetMessage,
    },
}

/// A worker's answer.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Response {
    /// The library's description.
    Described(Description),
    /// G, row-major, as f64 bit patterns.
    Computed(Vec<u64>),
    /// The library could not be loaded as a plugin: a one-line cause and the details.
    LoadFailed { summary: String, details: String },
    /// The plugin returned an error.
    Failed(String),
}

/// Why a request got no answer.
#[derive(Debug, Clone, PartialEq)]
pub struct Fault {
    /// One line: `killed by SIGSEGV`, `timed out after 30 s`, ...
    pub summary: String,
    /// The worker's stderr tail and exit status.
    pub details: String,
}

fn signal_name(sig: i32) -> String {
    let name = match sig {
        libc::SIGABRT => "SIGABRT",
        libc::SIGSEGV => "SIGSEGV",
        libc::SIGBUS => "SIGBUS",
        libc::SIGILL => "SIGILL",
        libc::SIGFPE => "SIGFPE",
        libc::SIGKILL => "SIGKILL",
        libc::SIGTRAP => "SIGTRAP",
        libc::SIGTERM => "SIGTERM",
        _ => return format!("signal {sig}"),
    };
    format!("{name} (signal {sig})")
}

/// The last non-empty lines of a worker's stderr, as `: it said "…"` (at most 300
/// characters), or nothing when it said nothing.
fn last_words(tail: &str) -> String {
    let lines: Vec<&str> = tail
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with("note: run with `RUST_BACKTRACE"))
        .collect();
    if lines.is_empty() {
        return String::new();
    }
    let text = lines[lines.len().saturating_sub(2)..].join(" ");
    let cut: String = text.chars().take(300).collect();
    let more = if cut.len() < text.len() { "…" } else { "" };
    format!(": it said \"{cut}{more}\"")
}

/// The most of a worker's stdout (its one-line answer) the host keeps.
const ANSWER_CAP: usize = 16 << 20;

/// The most of a worker's stderr the host keeps: its last bytes, for the message and the log.
const STDERR_TAIL: usize = 64 << 10;

/// How long the host waits for a worker's pipes to end once it has exited and its group is
/// killed (a process that left the group may still hold them).
const DRAIN_GRACE: Duration = Duration::from_secs(1);

/// How often a call waiting for its worker checks the time limit and a stop.
const CHECK_EVERY: Duration = Duration::from_millis(10);

/// Stop a worker and everything in its process group.
fn kill_group(group: libc::pid_t) {
    // SAFETY: a signal to a process group this host created; a gone group is ESRCH.
    unsafe {
        libc::kill(-group, libc::SIGKILL);
    }
}

/// A pipe read on its own thread into a bounded buffer: its first `cap` bytes for the answer
/// (more is flagged as cut), or its last `cap` bytes for stderr.
struct Drain {
    buffer: std::sync::Arc<std::sync::Mutex<(Vec<u8>, bool)>>,
    done: std::sync::mpsc::Receiver<()>,
}

impl Drain {
    fn start(pipe: Option<Box<dyn std::io::Read + Send>>, cap: usize, keep_tail: bool) -> Self {
        let buffer = std::sync::Arc::new(std::sync::Mutex::new((Vec::new(), false)));
        let (tx, done) = std::sync::mpsc::channel();
        let shared = std::sync::Arc::clone(&buffer);
        std::thread::spawn(move || {
            if let Some(mut p) = pipe {
                let mut chunk = vec![0u8; 64 << 10];
                loop {
                    match p.read(&mut chunk) {
                        Ok(0) | Err(_) => break,
                        Ok(n) => {
                            let Ok(mut b) = shared.lock() else { break };
                            b.0.extend_from_slice(&chunk[..n]);
                            if b.0.len() > cap {
                                b.1 = true;
                                if keep_tail {
                                    let cut = b.0.len() - cap;
                                    b.0.drain(..cut);
                                } else {
                                    b.0.truncate(cap);
                                }
                            }
                        }
                    }
                }
            }
            let _ = tx.send(());
        });
        Self { buffer, done }
    }

    /// What was read (waiting at most [`DRAIN_GRACE`] for the pipe's end), and whether some
    /// was left out.
    fn finish(self) -> (Vec<u8>, bool) {
        let _ = self.done.recv_timeout(DRAIN_GRACE);
        self.buffer
            .lock()
            .map(|b| (b.0.clone(), b.1))
            .unwrap_or_default()
    }
}

/// Run one request for `file` in a fresh worker, within [`timeout`]; `cancel` stops waiting
/// and kills the worker.
pub fn call(
    file: &Path,
    request: &Request,
    cancel: Option<&AtomicBool>,
) -> Result<Response, Fault> {
    let fault = |summary: String, details: String| Fault { summary, details };
    let bin = worker_binary().map_err(|e| fault(e.clone(), e))?;
    let text = serde_json::to_string(request)
        .map_err(|e| fault(format!("cannot encode the request: {e}"), String::new()))?;
    let mut command = Command::new(&bin);
    command
        .arg(WORKER_COMMAND)
        .arg(file)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    {
        use std::os::unix::process::CommandExt as _;
        // Its own process group, so that whatever the plugin forks is stopped with it.
        command.process_group(0);
        let host = std::process::id() as libc::pid_t;
        // SAFETY: only async-signal-safe calls between fork and exec. The worker dies with
        // the host (a killed host leaves no worker running on), and one forked after the
        // host already died exits at once.
        unsafe {
            command.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                if libc::getppid() != host {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
    }
    let mut child = command.spawn().map_err(|e| {
        fault(
            format!("cannot start a plugin worker ({}): {e}", bin.display()),
            String::new(),
        )
    })?;
    // Feed the request and drain both pipes on their own threads, so that neither side can
    // block the other on a full pipe.
    let stdin = child.stdin.take();
    let feeder = std::thread::spawn(move || {
        if let Some(mut s) = stdin {
            let _ = s.write_all(text.as_bytes());
            let _ = s.write_all(b"\n");
        }
    });
    let out = Drain::start(
        child.stdout.take().map(|p| Box::new(p) as _),
        ANSWER_CAP,
        false,
    );
    let err = Drain::start(
        child.stderr.take().map(|p| Box::new(p) as _),
        STDERR_TAIL,
        true,
    );
    let group = child.id() as libc::pid_t;
    let limit = timeout();
    let started = Instant::now();
    // The exit is awaited on its own thread and heard at once (polling it cost up to a poll
    // interval per call); this thread wakes every CHECK_EVERY to honour the limit and `cancel`.
    let (exited_tx, exited) = std::sync::mpsc::channel();
    let waiter = std::thread::spawn(move || {
        let _ = exited_tx.send(child.wait());
    });
    let status = loop {
        match exited.recv_timeout(CHECK_EVERY) {
            Ok(Ok(status)) => break Ok(status),
            Ok(Err(e)) => break Err(format!("cannot wait for the plugin worker: {e}")),
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                break Err("lost the plugin worker's exit status".to_string())
            }
        }
        if started.elapsed() > limit {
            kill_group(group);
            let _ = exited.recv();
            break Err(format!(
                "timed out after {} s (--plugin-timeout) and was stopped",
                limit.as_secs_f64()
            ));
        }
        if cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            kill_group(group);
            let _ = exited.recv();
            break Err("stopped by the user".to_string());
        }
    };
    let _ = waiter.join();
    // Whatever the worker left behind (a process it forked) goes too: it would hold the
    // pipes open, and the host would wait for their end.
    kill_group(group);
    let _ = feeder.join();
    let (stdout, answer_cut) = out.finish();
    let (stderr, _) = err.finish();
    if answer_cut {
        return Err(fault(
            format!(
                "the plugin worker's answer is longer than {} MiB and was cut",
                ANSWER_CAP >> 20
            ),
            String::new(),
        ));
    }
    let tail = {
        let text = String::from_utf8_lossy(&stderr);
        let start = text.len().saturating_sub(2000);
        let start = (start..text.len())
            .find(|&i| text.is_char_boundary(i))
            .unwrap_or(text.len());
        text[start..].trim().to_string()
    };
    let status = status.map_err(|e| fault(e, tail.clone()))?;
    let answer = String::from_utf8_lossy(&stdout);
    if let Some(line) = answer.lines().rev().find(|l| !l.trim().is_empty()) {
        if let Ok(r) = serde_json::from_str::<Response>(line) {
            // What the plugin printed goes to the log, as the author kit says, also when the
            // call succeeded.
            if !tail.is_empty() {
                crate::log::write(&format!("plugin {}: it printed:\n{tail}", file.display()));
            }
            return Ok(r);
        }
    }
    use std::os::unix::process::ExitStatusExt as _;
    // A crash's own last words (a panic under `panic = "abort"`, "has overflowed its stack")
    // belong in the one-line message, not only in the log.
    let said = last_words(&tail);
    let summary = match (status.signal(), status.code()) {
        (Some(sig), _) => format!("the plugin crashed: killed by {}{said}", signal_name(sig)),
        (None, Some(code)) => {
            format!("the plugin worker exited with code {code} without an answer")
        }
        (None, None) => "the plugin worker ended without an answer".to_string(),
    };
    Err(fault(summary, format!("{status}; worker stderr:\n{tail}")))
}

/// The worker's side: answer one request for `file` read from stdin. Returns the exit code.
pub fn serve(file: &Path) -> ExitCode {
    // Keep the real stdout for the answer; whatever the plugin prints goes to stderr.
    // SAFETY: plain descriptor duplication on descriptors this process owns.
    let answer_fd = unsafe { libc::dup(libc::STDOUT_FILENO) };
    if answer_fd < 0 || unsafe { libc::dup2(libc::STDERR_FILENO, libc::STDOUT_FILENO) } < 0 {
        crate::stderr_line!("plugin worker: cannot set up its output");
        return ExitCode::from(2);
    }
    // SAFETY: `answer_fd` is a fresh descriptor owned by nothing else.
    let mut answer = unsafe { <std::fs::File as std::os::fd::FromRawFd>::from_raw_fd(answer_fd) };
    let mut line = String::new();
    if std::io::stdin().read_line(&mut line).is_err() {
        crate::stderr_line!("plugin worker: cannot read the request");
        return ExitCode::from(2);
    }
    let response = match serde_json::from_str::<Request>(&line) {
        Ok(request) => respond(file, request),
        Err(e) => Response::Failed(format!("plugin worker: bad request: {e}")),
    };
    let text = serde_json::to_string(&response).unwrap_or_default();
    if writeln!(answer, "{text}")
        .and_then(|()| answer.flush())
        .is_err()
    {
        return ExitCode::from(2);
    }
    ExitCode::SUCCESS
}

/// Answer a request in this process: what a worker does, and the in-process peer of the
/// plugin bench. The host never calls it (it would load the plugin into the host).
pub fn respond(file: &Path, request: Request) -> Response {
    let lib = match library::open(file) {
        Ok(l) => l,
        Err(e) => {
            return Response::LoadFailed {
                summary: e.summary,
                details: e.details,
            }
        }
    };
    match request {
        Request::Describe => Response::Described(Description {
            name: lib.name.clone(),
            version: lib.version.clone(),
            description: lib.description.clone(),
            params: lib.params.iter().map(ParamInfo::of).collect(),
        }),
        Request::Compute { dz, params, data } => {
            let object_names = library::rstrs(&data.object_names);
            let joint_names = library::rstrs(&data.joint_names);
            let view = DatasetView {
                n: data.n,
                d: data.d,
                values: data.values.as_slice().into(),
                degrees: data.degrees.as_slice().into(),
                objects: data.objects.as_slice().into(),
                grasp_types: data.grasp_types.as_slice().into(),
                object_names: object_names.as_slice().into(),
                joint_names: joint_names.as_slice().into(),
            };
            match lib.metric_tensor(&view, dz, &params) {
                Ok(g) => Response::Computed(g.iter().map(|v| v.to_bits()).collect()),
                Err(e) => Response::Failed(e),
            }
        }
    }
}
