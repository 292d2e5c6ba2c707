//! The wheel controller over a serial port: the line protocol and the driver.
//! The protocol is specified in docs/wheel-protocol.md.

pub mod config;
pub mod driver;
pub mod line;
mod link;
pub mod protocol;
pub mod wire;

pub use config::{SerialConfig, CONTROLLER_WATCHDOG_MS};
pub use driver::SerialWheelController;
pub use line::LineAssembler;
pub use protocol::{Command, ProtocolError, Reply, ReplyBody};
