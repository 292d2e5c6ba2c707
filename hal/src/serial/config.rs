//! Configuration of the serial wheel controller (the `[devices.wheel]` table).

use serde::{Deserialize, Serialize};

/// How to reach the wheel controller over a serial line (8N1, no flow control).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SerialConfig {
    /// Device path of the controller's serial port.
    pub port: String,
    /// Line speed in baud.
    pub baud: u32,
    /// How long to wait for the answer to one command, in ms.
    pub reply_timeout_ms: u64,
    /// How often to send a heartbeat while a move runs, in ms; keep it well below the
    /// controller's watchdog (500 ms).
    pub heartbeat_interval_ms: u64,
    /// How many times to resend a request (never a move) that got no answer.
    pub retries: u32,
}

impl Default for SerialConfig {
    fn default() -> Self {
        SerialConfig {
            port: "/dev/ttyUSB0".into(),
            baud: 115_200,
            reply_timeout_ms: 200,
            heartbeat_interval_ms: 200,
            retries: 2,
        }
    }
}

/// The controller's watchdog the heartbeat must beat, in ms.
pub const CONTROLLER_WATCHDOG_MS: u64 = 500;

impl SerialConfig {
    /// Problems with the values, as (key path under `key_prefix`, reason); empty when fine.
    pub fn validate(&self, key_prefix: &str) -> Vec<(String, String)> {
        let mut p = crate::problems::Problems::new(key_prefix);
        p.check(
            "port",
            !self.port.trim().is_empty(),
            "must name a serial device, e.g. /dev/ttyUSB0",
        );
        p.check("baud", self.baud > 0, "must be a positive baud rate, e.g. 115200");
        p.check(
            "reply_timeout_ms",
            (1..=10_000).contains(&self.reply_timeout_ms),
            "must be between 1 and 10000",
        );
        p.check("heartbeat_interval_ms", self.heartbeat_interval_ms > 0, "must be positive");
        p.check(
            "heartbeat_interval_ms",
            self.heartbeat_interval_ms * 2 <= CONTROLLER_WATCHDOG_MS,
            "must be at most half the controller watchdog (500 ms)",
        );
        p.check("retries", self.retries <= 10, "must be at most 10");
        p.into_vec()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_bad_values_name_their_key() {
        assert!(SerialConfig::default().validate("devices.wheel").is_empty());
        let c = SerialConfig { baud: 0, heartbeat_interval_ms: 400, ..Default::default() };
        let keys: Vec<String> = c.validate("devices.wheel").into_iter().map(|(k, _)| k).collect();
        assert_eq!(keys, ["devices.wheel.baud", "devices.wheel.heartbeat_interval_ms"]);
    }

    #[test]
    fn unknown_fields_are_rejected() {
        assert!(toml::from_str::<SerialConfig>("port = \"/dev/ttyS1\"\nbaud = 9600").is_ok());
        assert!(toml::from_str::<SerialConfig>("prot = \"/dev/ttyS1\"").is_err());
    }
}
