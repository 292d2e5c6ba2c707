//! The systemd notification protocol (`sd_notify(3)`), without libsystemd and without `unsafe`.
//!
//! Under a `Type=notify` unit systemd passes `NOTIFY_SOCKET` (a socket path, or `@name` for
//! a socket in the abstract namespace) and, with `WatchdogSec=`, `WATCHDOG_USEC` and
//! `WATCHDOG_PID`. A notification is one datagram of newline-separated `KEY=VALUE` lines:
//! `READY=1` once the service is up, `STATUS=...` for `systemctl status`, `WATCHDOG=1` as the
//! keep-alive, `STOPPING=1` when shutting down. Outside systemd (no `NOTIFY_SOCKET`) every call
//! is a no-op that returns `Ok`, so the daemon runs the same from a shell.
//!
//! ```no_run
//! use dsloc::notify::Notifier;
//! # fn main() -> Result<(), dsloc::notify::NotifyError> {
//! let notifier = Notifier::from_env()?;
//! notifier.status("opening devices")?;
//! notifier.ready()?;
//! if let Some(every) = notifier.watchdog_interval() {
//!     // ping at least this often while healthy
//!     notifier.watchdog()?;
//!     # let _ = every;
//! }
//! notifier.stopping()?;
//! # Ok(())
//! # }
//! ```

use std::ffi::OsStr;
use std::io;
use std::os::linux::net::SocketAddrExt;
use std::os::unix::ffi::OsStrExt;
use std::os::unix::net::{SocketAddr, UnixDatagram};
use std::time::Duration;

/// Longest a notification may wait for room in the receiver's queue; systemd drains its
/// socket promptly, and a blocked control loop is worse than a lost status line.
pub const SEND_TIMEOUT: Duration = Duration::from_secs(1);

/// A notification could not be prepared or sent.
#[derive(Debug, thiserror::Error)]
pub enum NotifyError {
    /// An environment variable set by the service manager holds an unusable value.
    #[error("{variable}={value:?}: {reason}")]
    BadValue {
        /// The variable, e.g. `WATCHDOG_USEC`.
        variable: &'static str,
        /// Its value (lossily converted to UTF-8).
        value: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The socket named by `NOTIFY_SOCKET` cannot be addressed (e.g. the path is too long).
    #[error("notify socket {socket}: bad address: {source}")]
    Address {
        /// The socket as `NOTIFY_SOCKET` names it.
        socket: String,
        #[source]
        source: io::Error,
    },
    /// The local datagram socket to send from could not be created or configured.
    #[error("notify socket {socket}: cannot create a datagram socket: {source}")]
    Socket {
        /// The socket as `NOTIFY_SOCKET` names it.
        socket: String,
        #[source]
        source: io::Error,
    },
    /// Sending a notification failed (no listener at the socket, queue full, ...).
    #[error("notify socket {socket}: sending {message:?}: {source}")]
    Send {
        /// The socket as `NOTIFY_SOCKET` names it.
        socket: String,
        /// The notification that was not delivered.
        message: String,
        #[source]
        source: io::Error,
    },
}

/// Where notifications go: an unbound datagram socket and the service manager's address.
#[derive(Debug)]
struct Target {
    socket: UnixDatagram,
    addr: SocketAddr,
    /// `NOTIFY_SOCKET` as given, for messages.
    name: String,
}

/// Sends notifications to the service manager; a no-op outside one. `Send + Sync`: the control
/// loop and a supervisor thread may share one (e.g. in an `Arc`).
#[derive(Debug)]
pub struct Notifier {
    target: Option<Target>,
    watchdog: Option<Duration>,
}

impl Notifier {
    /// From the process environment: `NOTIFY_SOCKET`, `WATCHDOG_USEC`, `WATCHDOG_PID`.
    ///
    /// Without `NOTIFY_SOCKET` the notifier is disabled and the watchdog variables are ignored.
    /// The watchdog is ignored too when `WATCHDOG_PID` names another process.
    pub fn from_env() -> Result<Notifier, NotifyError> {
        let Some(socket) = std::env::var_os("NOTIFY_SOCKET") else {
            return Ok(Notifier::disabled());
        };
        let usec = utf8_var("WATCHDOG_USEC")?;
        let pid = utf8_var("WATCHDOG_PID")?;
        Notifier::from_vars(Some(&socket), usec.as_deref(), pid.as_deref())
    }

    /// From the values of `NOTIFY_SOCKET`, `WATCHDOG_USEC` and `WATCHDOG_PID` (`None`: unset);
    /// the testable core of [`Notifier::from_env`].
    pub fn from_vars(
        notify_socket: Option<&OsStr>,
        watchdog_usec: Option<&str>,
        watchdog_pid: Option<&str>,
    ) -> Result<Notifier, NotifyError> {
        let Some(raw) = notify_socket else {
            return Ok(Notifier::disabled());
        };
        let target = Target::new(raw)?;
        let watchdog = watchdog_period(watchdog_usec, watchdog_pid, std::process::id())?;
        Ok(Notifier { target: Some(target), watchdog })
    }

    /// A notifier that sends nothing (every call returns `Ok`).
    pub fn disabled() -> Notifier {
        Notifier { target: None, watchdog: None }
    }

    /// Whether notifications go anywhere (a `NOTIFY_SOCKET` was given).
    pub fn is_enabled(&self) -> bool {
        self.target.is_some()
    }

    /// The socket as `NOTIFY_SOCKET` names it (`@name` for an abstract one), if enabled.
    pub fn socket(&self) -> Option<&str> {
        self.target.as_ref().map(|t| t.name.as_str())
    }

    /// How often to send [`Notifier::watchdog`]: half of `WATCHDOG_USEC`, the usual practice.
    /// `None` when the unit has no watchdog (or it is meant for another process).
    pub fn watchdog_interval(&self) -> Option<Duration> {
        self.watchdog.map(|t| t / 2)
    }

    /// `READY=1`: start-up is complete (the devices are open).
    pub fn ready(&self) -> Result<(), NotifyError> {
        self.send("READY=1")
    }

    /// `STATUS=text`, shown by `systemctl status`. Newlines (and CR, NUL) become spaces: the
    /// protocol separates assignments by newlines.
    pub fn status(&self, text: &str) -> Result<(), NotifyError> {
        let clean: String =
            text.chars().map(|c| if matches!(c, '\n' | '\r' | '\0') { ' ' } else { c }).collect();
        self.send(&format!("STATUS={clean}"))
    }

    /// `WATCHDOG=1`: the keep-alive; at least every [`Notifier::watchdog_interval`].
    pub fn watchdog(&self) -> Result<(), NotifyError> {
        self.send("WATCHDOG=1")
    }

    /// `STOPPING=1`: shutdown has begun (e.g. on SIGTERM).
    pub fn stopping(&self) -> Result<(), NotifyError> {
        self.send("STOPPING=1")
    }

    /// `EXTEND_TIMEOUT_USEC=...`: the current start-up or shutdown step needs `by` more time
    /// than the unit's timeout (e.g. stopping the base, closing a recording).
    pub fn extend_timeout(&self, by: Duration) -> Result<(), NotifyError> {
        self.send(&format!("EXTEND_TIMEOUT_USEC={}", by.as_micros()))
    }

    /// Send `message` as one datagram, unchanged (newline-separated `KEY=VALUE` lines).
    pub fn send(&self, message: &str) -> Result<(), NotifyError> {
        let Some(t) = &self.target else {
            return Ok(());
        };
        match t.socket.send_to_addr(message.as_bytes(), &t.addr) {
            Ok(_) => Ok(()),
            Err(source) => {
                Err(NotifyError::Send { socket: t.name.clone(), message: message.into(), source })
            }
        }
    }
}

impl Target {
    fn new(raw: &OsStr) -> Result<Target, NotifyError> {
        let name = raw.to_string_lossy().into_owned();
        let bytes = raw.as_bytes();
        let addr = match bytes.first() {
            Some(b'@') => SocketAddr::from_abstract_name(bytes.get(1..).unwrap_or_default()),
            Some(b'/') => SocketAddr::from_pathname(raw),
            _ => {
                return Err(NotifyError::BadValue {
                    variable: "NOTIFY_SOCKET",
                    value: name,
                    reason: "expected an absolute socket path or @name (abstract socket)",
                })
            }
        }
        .map_err(|source| NotifyError::Address { socket: name.clone(), source })?;
        let sock_err = |source| NotifyError::Socket { socket: name.clone(), source };
        let socket = UnixDatagram::unbound().map_err(sock_err)?;
        socket.set_write_timeout(Some(SEND_TIMEOUT)).map_err(sock_err)?;
        Ok(Target { socket, addr, name })
    }
}

/// The watchdog timeout from `WATCHDOG_USEC`, unless `WATCHDOG_PID` names a process other than
/// `own_pid`.
fn watchdog_period(
    usec: Option<&str>,
    pid: Option<&str>,
    own_pid: u32,
) -> Result<Option<Duration>, NotifyError> {
    let Some(usec) = usec else {
        return Ok(None);
    };
    let micros = match usec.trim().parse::<u64>() {
        Ok(0) | Err(_) => {
            return Err(NotifyError::BadValue {
                variable: "WATCHDOG_USEC",
                value: usec.into(),
                reason: "expected a positive number of microseconds",
            })
        }
        Ok(v) => v,
    };
    if let Some(pid) = pid {
        match pid.trim().parse::<u32>() {
            Ok(p) if p > 0 => {
                if p != own_pid {
                    return Ok(None);
                }
            }
            _ => {
                return Err(NotifyError::BadValue {
                    variable: "WATCHDOG_PID",
                    value: pid.into(),
                    reason: "expected a process id",
                })
            }
        }
    }
    Ok(Some(Duration::from_micros(micros)))
}

/// An environment variable as UTF-8 (`None`: unset).
fn utf8_var(variable: &'static str) -> Result<Option<String>, NotifyError> {
    match std::env::var_os(variable) {
        None => Ok(None),
        Some(v) => match v.into_string() {
            Ok(s) => Ok(Some(s)),
            Err(v) => Err(NotifyError::BadValue {
                variable,
                value: v.to_string_lossy().into_owned(),
                reason: "not valid UTF-8",
            }),
        },
    }
}

#[cfg(test)]
mod tests;
