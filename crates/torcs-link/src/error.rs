//! Error types of torcs-link.

use std::time::Duration;

use crate::output::ServerOutput;

/// A datagram that is not a well-formed SCR message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParseError {
    /// A byte where another was expected.
    #[error("unexpected byte {found:#04x} at offset {offset}: expected {expected}")]
    UnexpectedByte {
        /// Byte offset in the datagram.
        offset: usize,
        /// The byte found.
        found: u8,
        /// What was expected.
        expected: &'static str,
    },
    /// A group `(` with no name.
    #[error("group without a name at offset {offset}")]
    EmptyName {
        /// Byte offset.
        offset: usize,
    },
    /// A group that is never closed.
    #[error("group {name:?} opened at offset {offset} is not closed")]
    Unterminated {
        /// The group's name (lossy UTF-8, truncated).
        name: String,
        /// Byte offset of its `(`.
        offset: usize,
    },
    /// A value that is not a finite number (or not an integer where one is required).
    #[error("field {field}[{index}] at offset {offset}: {text:?} is not a valid finite number")]
    BadNumber {
        /// The field.
        field: &'static str,
        /// Index of the value within the field.
        index: usize,
        /// Byte offset of the value.
        offset: usize,
        /// The offending text (lossy, truncated).
        text: String,
    },
    /// A field with the wrong number of values.
    #[error("field {field} has {found} values, expected {expected}")]
    Arity {
        /// The field.
        field: &'static str,
        /// Values expected.
        expected: usize,
        /// Values found.
        found: usize,
    },
    /// A required field is absent.
    #[error("field {field} is missing")]
    MissingField {
        /// The field.
        field: &'static str,
    },
    /// A field appears twice.
    #[error("field {field} appears twice (second at offset {offset})")]
    DuplicateField {
        /// The field.
        field: &'static str,
        /// Byte offset of the second occurrence's name.
        offset: usize,
    },
    /// A `***…***` message the protocol does not define.
    #[error("unknown special message {text:?}")]
    UnknownSpecial {
        /// Its text (lossy, truncated).
        text: String,
    },
    /// Not an identification message of the expected client id.
    #[error("not an identification message")]
    NotInit,
}

/// An invalid configuration value: the field, the allowed range and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ParamsError {
    /// A number outside its allowed range.
    #[error("{field} = {value} is outside the allowed range {allowed}")]
    OutOfRange {
        /// The field (dotted path).
        field: &'static str,
        /// Allowed values.
        allowed: &'static str,
        /// The value given.
        value: String,
    },
    /// A string field that must not be empty or contains forbidden characters.
    #[error("{field} = {value:?} is invalid: {allowed}")]
    BadText {
        /// The field.
        field: &'static str,
        /// What is allowed.
        allowed: &'static str,
        /// The value given.
        value: String,
    },
    /// A combination of fields that cannot work.
    #[error("{field}: {reason}")]
    Inconsistent {
        /// The field at fault.
        field: &'static str,
        /// Why.
        reason: &'static str,
    },
}

/// Failure of the SCR client, the server process or the environment.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TorcsError {
    /// A socket operation failed.
    #[error("{context}: {source}")]
    Io {
        /// What was being done.
        context: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// The server never answered the identification.
    #[error("no ***identified*** from {addr} within {waited:?} ({attempts} SCR(init) sent){output}")]
    IdentifyTimeout {
        /// Server address.
        addr: String,
        /// Time waited.
        waited: Duration,
        /// Identification messages sent.
        attempts: u32,
        /// The launched server's last output (empty without a launch).
        output: ServerOutput,
    },
    /// The server stopped sending sensor messages.
    #[error("no message from the server at {addr} within {waited:?} (it hangs or is gone)")]
    StepTimeout {
        /// Server address.
        addr: String,
        /// Time waited.
        waited: Duration,
    },
    /// No ***restart*** after `meta 1`.
    #[error(
        "no ***restart*** within {waited:?} after meta 1 (TORCS 1.3.7 console mode dies on meta 1: use reset = \"relaunch\")"
    )]
    RestartTimeout {
        /// Time waited.
        waited: Duration,
    },
    /// Nothing listens on the server port any more (ICMP port unreachable).
    #[error("the server at {addr} is gone (connection refused)")]
    ServerGone {
        /// Server address.
        addr: String,
    },
    /// The launched server process exited.
    #[error("the server process {program} exited: {status}{output}")]
    ServerExited {
        /// Program launched.
        program: String,
        /// Its exit status.
        status: String,
        /// Its last output.
        output: ServerOutput,
    },
    /// The server's UDP port stayed in use (another server, or a leftover of a killed one, holds it).
    #[error(
        "UDP port {port} is still in use after {waited:?} (another server or a leftover process holds it: `ss -uanp | grep :{port}`)"
    )]
    PortBusy {
        /// The port.
        port: u16,
        /// Time waited.
        waited: Duration,
    },
    /// The server process could not be started.
    #[error("cannot launch {program}: {source}")]
    Launch {
        /// Program.
        program: String,
        /// The OS error.
        source: std::io::Error,
    },
    /// A datagram from the server did not parse.
    #[error("bad message from the server: {0}")]
    Parse(#[from] ParseError),
    /// A message that makes no sense at this point of the protocol.
    #[error("unexpected {got} while {while_doing}")]
    Protocol {
        /// What arrived.
        got: &'static str,
        /// What the client was doing.
        while_doing: &'static str,
    },
    /// The simulator could not start.
    #[error("simulator: {0}")]
    Sim(String),
}

impl TorcsError {
    /// `true` for the failures of a server that died, hung or vanished (the environment truncates the
    /// episode and restarts the server): exited, step/identify/restart timeouts, gone, a busy port
    /// and socket errors. Parse and protocol errors (bugs), launch and simulator errors are not.
    pub fn is_server_failure(&self) -> bool {
        matches!(
            self,
            Self::ServerExited { .. }
                | Self::StepTimeout { .. }
                | Self::IdentifyTimeout { .. }
                | Self::RestartTimeout { .. }
                | Self::ServerGone { .. }
                | Self::PortBusy { .. }
                | Self::Io { .. }
        )
    }

    pub(crate) fn io(context: impl Into<String>, source: std::io::Error) -> Self {
        Self::Io { context: context.into(), source }
    }
}

impl From<TorcsError> for rl_core::EnvError {
    fn from(e: TorcsError) -> Self {
        rl_core::EnvError::Backend(Box::new(e))
    }
}
