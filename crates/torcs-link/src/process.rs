//! The server process, owned as a child and killed by its handle (never by name).

use std::process::{Child, Command, Stdio};

use crate::config::LaunchConfig;
use crate::error::TorcsError;

/// A launched server (TORCS, or the `scr-sim` binary); killed and reaped on drop.
#[derive(Debug)]
pub struct ServerProcess {
    child: Child,
    program: String,
}

impl ServerProcess {
    /// Starts `launch.program` with its arguments, extra environment and working directory;
    /// standard input and output are discarded.
    ///
    /// # Errors
    /// [`TorcsError::Launch`] if the program cannot be started.
    pub fn spawn(launch: &LaunchConfig) -> Result<Self, TorcsError> {
        let program = launch.program.display().to_string();
        let mut cmd = Command::new(&launch.program);
        cmd.args(&launch.args)
            .envs(&launch.env)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        if let Some(cwd) = &launch.cwd {
            cmd.current_dir(cwd);
        }
        let child = cmd.spawn().map_err(|source| TorcsError::Launch { program: program.clone(), source })?;
        Ok(Self { child, program })
    }

    /// The OS process id.
    pub fn id(&self) -> u32 {
        self.child.id()
    }

    /// `Ok` while the process runs.
    ///
    /// # Errors
    /// [`TorcsError::ServerExited`] once it has exited.
    pub fn check_alive(&mut self) -> Result<(), TorcsError> {
        match self.child.try_wait() {
            Ok(None) => Ok(()),
            Ok(Some(status)) => {
                Err(TorcsError::ServerExited { program: self.program.clone(), status: status.to_string() })
            }
            Err(e) => Err(TorcsError::io(format!("waiting for {}", self.program), e)),
        }
    }

    /// Kills the process by its handle and reaps it.
    pub fn kill(&mut self) {
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

impl Drop for ServerProcess {
    fn drop(&mut self) {
        self.kill();
    }
}
