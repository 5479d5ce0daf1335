//! The server's voice: its stdout and stderr, read by threads into an in-memory tail of the last
//! lines and, optionally, a size-bounded log file (rotated to `<log>.1`).

use std::collections::VecDeque;
use std::fmt;
use std::fs::{File, OpenOptions};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Lines of server output kept in memory and quoted in errors.
pub const TAIL_LINES: usize = 20;
/// Size at which the log file is rotated to `<log>.1` (the previous `.1` is replaced).
pub const LOG_MAX_BYTES: u64 = 1 << 20;
/// Longest line kept; longer lines are cut into pieces of this size.
const MAX_LINE: usize = 4096;

/// The last lines a server printed (stdout and stderr interleaved as they arrived), quoted in errors.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct ServerOutput(pub Vec<String>);

impl ServerOutput {
    /// `true` when the server printed nothing (or no server was launched).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// `true` when some line contains `needle`.
    pub fn contains(&self, needle: &str) -> bool {
        self.0.iter().any(|l| l.contains(needle))
    }
}

impl fmt::Display for ServerOutput {
    /// Empty when there is nothing to quote; else `"\n  server output (last N lines):\n    …"`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return Ok(());
        }
        write!(f, "\n  server output (last {} lines):", self.0.len())?;
        for l in &self.0 {
            write!(f, "\n    {l}")?;
        }
        Ok(())
    }
}

#[derive(Debug)]
struct LogFile {
    path: PathBuf,
    file: File,
    size: u64,
    max: u64,
    failed: bool,
}

fn rotated(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".1");
    path.with_file_name(name)
}

impl LogFile {
    fn open(path: &Path, max: u64) -> std::io::Result<Self> {
        let file = OpenOptions::new().create(true).append(true).open(path)?;
        let size = file.metadata()?.len();
        Ok(Self { path: path.to_path_buf(), file, size, max, failed: false })
    }

    fn write_line(&mut self, line: &str) {
        if self.failed {
            return;
        }
        let len = line.len() as u64 + 1;
        if self.size > 0 && self.size + len > self.max {
            let r = std::fs::rename(&self.path, rotated(&self.path))
                .and_then(|()| OpenOptions::new().create(true).write(true).truncate(true).open(&self.path));
            match r {
                Ok(f) => {
                    self.file = f;
                    self.size = 0;
                }
                Err(_) => {
                    self.failed = true;
                    return;
                }
            }
        }
        let mut buf = Vec::with_capacity(line.len() + 1);
        buf.extend_from_slice(line.as_bytes());
        buf.push(b'\n');
        if self.file.write_all(&buf).is_err() {
            self.failed = true;
        }
        self.size += len;
    }
}

#[derive(Debug)]
struct Inner {
    tail: VecDeque<String>,
    log: Option<LogFile>,
    open_streams: u32,
}

/// Where a server's output goes: the tail and the optional log file, shared with the reader threads.
#[derive(Debug)]
pub(crate) struct OutputSink {
    inner: Mutex<Inner>,
    closed: Condvar,
}

impl OutputSink {
    /// A sink with an optional log file (opened for appending; rotated at `max_bytes`).
    pub(crate) fn new(log: Option<&Path>, max_bytes: u64) -> std::io::Result<Arc<Self>> {
        let log = log.map(|p| LogFile::open(p, max_bytes)).transpose()?;
        Ok(Arc::new(Self {
            inner: Mutex::new(Inner { tail: VecDeque::with_capacity(TAIL_LINES), log, open_streams: 0 }),
            closed: Condvar::new(),
        }))
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Writes a line to the log file only (a launch header, say).
    pub(crate) fn note(&self, line: &str) {
        if let Some(l) = self.lock().log.as_mut() {
            l.write_line(line);
        }
    }

    fn push(&self, bytes: &[u8]) {
        let line = String::from_utf8_lossy(bytes);
        let line = line.trim_end_matches('\r');
        let mut g = self.lock();
        if let Some(l) = g.log.as_mut() {
            l.write_line(line);
        }
        if g.tail.len() == TAIL_LINES {
            g.tail.pop_front();
        }
        g.tail.push_back(line.to_string());
    }

    /// The last lines.
    pub(crate) fn tail(&self) -> ServerOutput {
        ServerOutput(self.lock().tail.iter().cloned().collect())
    }

    /// Waits at most `wait` until every stream reached end of file (the server's last words are in).
    pub(crate) fn wait_closed(&self, wait: Duration) {
        let start = Instant::now();
        let mut g = self.lock();
        while g.open_streams > 0 {
            let left = wait.saturating_sub(start.elapsed());
            if left.is_zero() {
                return;
            }
            g = match self.closed.wait_timeout(g, left) {
                Ok((g, _)) => g,
                Err(p) => p.into_inner().0,
            };
        }
    }

    /// Starts a thread that reads `stream` line by line into the sink until end of file.
    pub(crate) fn read_from(
        self: &Arc<Self>,
        stream: impl Read + Send + 'static,
        name: &str,
    ) -> std::io::Result<()> {
        self.lock().open_streams += 1;
        let sink = Arc::clone(self);
        let r = std::thread::Builder::new().name(name.to_string()).spawn(move || sink.pump(stream));
        if r.is_err() {
            self.close_one();
        }
        r.map(|_| ())
    }

    fn close_one(&self) {
        let mut g = self.lock();
        g.open_streams = g.open_streams.saturating_sub(1);
        self.closed.notify_all();
    }

    fn pump(&self, mut stream: impl Read) {
        let mut buf = [0u8; 8192];
        let mut line: Vec<u8> = Vec::with_capacity(256);
        loop {
            let n = match stream.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break,
            };
            for &b in &buf[..n] {
                if b == b'\n' {
                    self.push(&line);
                    line.clear();
                } else {
                    line.push(b);
                    if line.len() >= MAX_LINE {
                        self.push(&line);
                        line.clear();
                    }
                }
            }
        }
        if !line.is_empty() {
            self.push(&line);
        }
        self.close_one();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tail_keeps_the_last_lines_and_cuts_long_ones() {
        let sink = OutputSink::new(None, LOG_MAX_BYTES).unwrap();
        let mut text = String::new();
        for i in 0..30 {
            text.push_str(&format!("line {i}\r\n"));
        }
        text.push_str(&"x".repeat(MAX_LINE + 10));
        sink.read_from(std::io::Cursor::new(text.into_bytes()), "t").unwrap();
        sink.wait_closed(Duration::from_secs(5));
        let t = sink.tail();
        assert_eq!(t.0.len(), TAIL_LINES);
        // 30 numbered lines + a cut line (4096 x) + its 10-byte rest: the last 20 start at "line 12".
        assert_eq!(t.0[0], "line 12");
        assert_eq!(t.0[17], "line 29");
        assert_eq!(t.0[18].len(), MAX_LINE);
        assert_eq!(t.0[19], "x".repeat(10));
        assert!(t.to_string().starts_with("\n  server output (last 20 lines):\n    line 12\n"));
        assert_eq!(ServerOutput::default().to_string(), "");
    }

    #[test]
    fn log_rotates_at_the_limit() {
        let dir = std::env::temp_dir().join(format!("torcs-link-log-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("server.log");
        let _ = std::fs::remove_file(&path);
        let _ = std::fs::remove_file(rotated(&path));
        // 10-byte lines ("abcdefghi\n") into a 35-byte log: 3 lines fit (30 bytes), the 4th rotates.
        let sink = OutputSink::new(Some(&path), 35).unwrap();
        sink.read_from(std::io::Cursor::new(b"abcdefghi\n".repeat(7)), "t").unwrap();
        sink.wait_closed(Duration::from_secs(5));
        drop(sink);
        // 7 lines: 3 in the first file, rotated; 3 in the second, rotated; 1 in the third.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "abcdefghi\n");
        assert_eq!(std::fs::read_to_string(rotated(&path)).unwrap(), "abcdefghi\n".repeat(3));
        assert_eq!(rotated(&path).file_name().unwrap(), "server.log.1");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
