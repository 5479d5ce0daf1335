//! The server process *group*: the launched program and everything it starts (the `torcs` wrapper
//! script and its `torcs-bin`), ended together, with a watchdog that ends the group when its owner
//! dies without running any destructor (SIGKILL, the OOM killer, `panic = "abort"`).
//!
//! Unix only (process groups, `kill(2)`, `waitpid(2)`); Linux additionally makes the owner a child
//! subreaper so that orphaned grandchildren are reaped here and never linger as zombies that make a
//! dead group look alive.

use std::io::Write;
use std::net::UdpSocket;
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::process::{Child, ChildStdin, Command, ExitStatus, Stdio};
use std::sync::Arc;
use std::time::{Duration, Instant};

use crate::config::LaunchConfig;
use crate::error::TorcsError;
use crate::output::{LOG_MAX_BYTES, OutputSink, ServerOutput};

/// Time between SIGTERM to the group and SIGKILL to whatever is left of it.
pub const TERM_GRACE: Duration = Duration::from_millis(500);
/// Longest wait for the group to vanish after SIGKILL.
pub const KILL_WAIT: Duration = Duration::from_secs(5);
/// Longest wait for the server's UDP port to become free before a launch.
pub const PORT_WAIT: Duration = Duration::from_secs(2);
/// How long the server's last output is awaited once its group has ended.
const OUTPUT_WAIT: Duration = Duration::from_millis(200);
const POLL: Duration = Duration::from_millis(1);

/// Where coreutils installs the preload library of `stdbuf` (Debian/Ubuntu, Fedora, Arch, …).
const LIBSTDBUF: [&str; 4] = [
    "/usr/libexec/coreutils/libstdbuf.so",
    "/usr/lib/coreutils/libstdbuf.so",
    "/usr/lib/x86_64-linux-gnu/coreutils/libstdbuf.so",
    "/usr/lib64/coreutils/libstdbuf.so",
];

/// The environment that makes C stdio line-buffered (what `stdbuf -oL -eL` sets), if available.
fn line_buffered_env(launch: &LaunchConfig) -> Option<[(String, String); 3]> {
    let lib = LIBSTDBUF.iter().find(|p| std::path::Path::new(p).is_file())?;
    let preload = match launch.env.get("LD_PRELOAD").cloned().or_else(|| std::env::var("LD_PRELOAD").ok()) {
        Some(p) if !p.is_empty() => format!("{p}:{lib}"),
        _ => (*lib).to_string(),
    };
    Some([("LD_PRELOAD".into(), preload), ("_STDBUF_O".into(), "L".into()), ("_STDBUF_E".into(), "L".into())])
}

/// The watchdog: reads the group id, then blocks on its stdin. `done` = the owner ended the group
/// itself; end of file = the owner died: SIGTERM the group, wait [`TERM_GRACE`], SIGKILL it. It
/// ignores the terminal's and the owner's signals and runs in its own process group.
const WATCHDOG: &str = "trap '' INT HUP TERM QUIT; read pgid || exit 0; read cmd; \
    [ \"$cmd\" = done ] && exit 0; kill -TERM -$pgid 2>/dev/null; sleep 0.5; \
    kill -KILL -$pgid 2>/dev/null; exit 0";

fn errno() -> i32 {
    std::io::Error::last_os_error().raw_os_error().unwrap_or(0)
}

/// Makes this process a child subreaper (Linux), once: descendants orphaned by the launched
/// program are re-parented to it (and reaped by [`group_alive`]) instead of to init.
fn become_subreaper() {
    #[cfg(target_os = "linux")]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        // SAFETY: prctl with PR_SET_CHILD_SUBREAPER takes one integer argument and no pointers.
        ONCE.call_once(|| unsafe {
            libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1 as libc::c_ulong, 0, 0, 0);
        });
    }
}

/// Reaps every exited child of this process in group `pgid`; returns the status of `leader` if it
/// was among them.
fn reap_group(pgid: i32, leader: i32) -> Option<ExitStatus> {
    let mut leader_status = None;
    loop {
        let mut status: libc::c_int = 0;
        // SAFETY: waitpid writes one c_int through a valid pointer.
        let r = unsafe { libc::waitpid(-pgid, &raw mut status, libc::WNOHANG) };
        if r <= 0 {
            return leader_status;
        }
        if r == leader {
            leader_status = Some(ExitStatus::from_raw(status));
        }
    }
}

/// `true` while process group `pgid` has a member; exited members that are this process's
/// children (the launched program, and with the subreaper its orphaned descendants) are reaped
/// first, so zombies do not count.
pub fn group_alive(pgid: i32) -> bool {
    if pgid <= 1 {
        return false;
    }
    reap_group(pgid, 0);
    // SAFETY: kill with signal 0 only checks for existence and permission.
    let r = unsafe { libc::kill(-pgid, 0) };
    r == 0 || errno() == libc::EPERM
}

/// `true` if UDP `port` can be bound on all interfaces right now (nothing holds it).
pub fn port_is_free(port: u16) -> bool {
    UdpSocket::bind(("0.0.0.0", port)).is_ok()
}

/// Waits at most `wait` for UDP `port` to be free.
///
/// # Errors
/// [`TorcsError::PortBusy`] naming the port if it stays in use.
pub fn wait_port_free(port: u16, wait: Duration) -> Result<(), TorcsError> {
    let start = Instant::now();
    loop {
        match UdpSocket::bind(("0.0.0.0", port)) {
            Ok(_) => return Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::AddrInUse => {
                if start.elapsed() >= wait {
                    return Err(TorcsError::PortBusy { port, waited: start.elapsed() });
                }
                std::thread::sleep(Duration::from_millis(5));
            }
            Err(e) => return Err(TorcsError::io(format!("checking that UDP port {port} is free"), e)),
        }
    }
}

#[derive(Debug)]
struct Watchdog {
    child: Child,
    stdin: Option<ChildStdin>,
}

impl Watchdog {
    fn spawn() -> Result<Self, TorcsError> {
        let mut child = Command::new("/bin/sh")
            .arg("-c")
            .arg(WATCHDOG)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .process_group(0)
            .spawn()
            .map_err(|source| TorcsError::Launch { program: "/bin/sh (watchdog)".into(), source })?;
        let stdin = child.stdin.take();
        Ok(Self { child, stdin })
    }

    fn arm(&mut self, pgid: i32) {
        if let Some(s) = self.stdin.as_mut() {
            let _ = writeln!(s, "{pgid}");
            let _ = s.flush();
        }
    }

    /// Tells the watchdog the group is gone and reaps it.
    fn disarm(&mut self) {
        if let Some(mut s) = self.stdin.take() {
            let _ = writeln!(s, "done");
        }
        let _ = self.child.wait();
    }

    /// Closes the pipe without `done` (the watchdog then kills the group itself) and reaps the
    /// watchdog if it has already finished.
    fn release(&mut self) {
        self.stdin = None;
        let _ = self.child.try_wait();
    }
}

/// A launched server (TORCS, or the `scr-sim` binary) in its own process group; the whole group is
/// ended (SIGTERM, [`TERM_GRACE`], SIGKILL) and reaped on [`ServerProcess::kill`] and on drop, and by
/// a watchdog process if the owner dies first.
#[derive(Debug)]
pub struct ServerProcess {
    pid: i32,
    program: String,
    leader_status: Option<ExitStatus>,
    ended: bool,
    watchdog: Watchdog,
    output: Arc<OutputSink>,
}

impl ServerProcess {
    /// Starts `launch.program` with its arguments, extra environment and working directory in a
    /// new process group, after checking (for at most [`PORT_WAIT`]) that UDP `port`, if given, is
    /// free. Stdin is empty; stdout and stderr go to the in-memory tail and to `launch.log`.
    ///
    /// # Errors
    /// [`TorcsError::PortBusy`], [`TorcsError::Launch`] if the program cannot be started, or
    /// [`TorcsError::Io`] if the log file cannot be opened.
    pub fn spawn(launch: &LaunchConfig, port: Option<u16>) -> Result<Self, TorcsError> {
        become_subreaper();
        if let Some(port) = port {
            wait_port_free(port, PORT_WAIT)?;
        }
        let program = launch.program.display().to_string();
        let output = OutputSink::new(launch.log.as_deref(), LOG_MAX_BYTES).map_err(|e| {
            let path = launch.log.as_deref().map(|p| p.display().to_string()).unwrap_or_default();
            TorcsError::io(format!("opening the server log {path}"), e)
        })?;
        let mut watchdog = Watchdog::spawn()?;
        let mut cmd = Command::new(&launch.program);
        cmd.args(&launch.args)
            .envs(&launch.env)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .process_group(0);
        if let Some(cwd) = &launch.cwd {
            cmd.current_dir(cwd);
        }
        let buffered = if launch.line_buffered { line_buffered_env(launch) } else { None };
        if let Some(vars) = &buffered {
            cmd.envs(vars.iter().map(|(k, v)| (k.as_str(), v.as_str())));
        }
        let mut child = match cmd.spawn() {
            Ok(c) => c,
            Err(source) => {
                watchdog.release();
                let _ = watchdog.child.wait();
                return Err(TorcsError::Launch { program, source });
            }
        };
        let pid = child.id() as i32;
        watchdog.arm(pid);
        let how = if buffered.is_some() { ", line-buffered" } else { "" };
        output.note(&format!("--- torcs-link: launched {program} {:?} (pid {pid}{how}) ---", launch.args));
        let mut this = Self { pid, program, leader_status: None, ended: false, watchdog, output };
        let streams = [
            child.stdout.take().map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
            child.stderr.take().map(|s| Box::new(s) as Box<dyn std::io::Read + Send>),
        ];
        for (s, name) in streams.into_iter().zip(["server-stdout", "server-stderr"]) {
            if let Some(s) = s
                && let Err(e) = this.output.read_from(s, name)
            {
                this.kill();
                return Err(TorcsError::io("starting the server output reader", e));
            }
        }
        // `child` is dropped without waiting: the group is reaped with waitpid(-pgid).
        Ok(this)
    }

    /// The OS process id of the launched program (also the process group id).
    pub fn id(&self) -> u32 {
        self.pid as u32
    }

    /// The process group id of the server and everything it started.
    pub fn pgid(&self) -> i32 {
        self.pid
    }

    /// The last lines the server printed.
    pub fn output(&self) -> ServerOutput {
        self.output.tail()
    }

    fn status_text(&self) -> String {
        match self.leader_status {
            Some(s) => format!("{s} (and no process of its group is left)"),
            None => "no process of its group is left".into(),
        }
    }

    /// `Ok` while a process of the group runs (a launcher that exits 0 while its child serves is fine).
    ///
    /// # Errors
    /// [`TorcsError::ServerExited`], quoting the server's last output, once the group is empty.
    pub fn check_alive(&mut self) -> Result<(), TorcsError> {
        if !self.ended {
            if let Some(s) = reap_group(self.pid, self.pid) {
                self.leader_status = Some(s);
            }
            if group_alive(self.pid) {
                return Ok(());
            }
            self.ended = true;
            self.watchdog.disarm();
        }
        self.output.wait_closed(OUTPUT_WAIT);
        Err(TorcsError::ServerExited {
            program: self.program.clone(),
            status: self.status_text(),
            output: self.output.tail(),
        })
    }

    fn wait_gone(&mut self, wait: Duration) -> bool {
        let start = Instant::now();
        loop {
            if let Some(s) = reap_group(self.pid, self.pid) {
                self.leader_status = Some(s);
            }
            if !group_alive(self.pid) {
                return true;
            }
            if start.elapsed() >= wait {
                return false;
            }
            std::thread::sleep(POLL);
        }
    }

    /// Ends the whole group: SIGTERM, up to [`TERM_GRACE`] for it to go, then SIGKILL; reaps it.
    /// Idempotent.
    pub fn kill(&mut self) {
        if self.ended {
            return;
        }
        if let Some(s) = reap_group(self.pid, self.pid) {
            self.leader_status = Some(s);
        }
        if !group_alive(self.pid) {
            // Already gone: no signal to a group id the system may hand out again.
            self.ended = true;
            self.watchdog.disarm();
            self.output.wait_closed(OUTPUT_WAIT);
            return;
        }
        // SAFETY: kill(2) on our own process group id; no memory is involved.
        unsafe { libc::kill(-self.pid, libc::SIGTERM) };
        let mut gone = self.wait_gone(TERM_GRACE);
        if !gone {
            // SAFETY: as above.
            unsafe { libc::kill(-self.pid, libc::SIGKILL) };
            gone = self.wait_gone(KILL_WAIT);
        }
        if gone {
            self.ended = true;
            self.watchdog.disarm();
        } else {
            self.watchdog.release();
        }
        self.output.wait_closed(OUTPUT_WAIT);
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        self.kill();
    }
}
