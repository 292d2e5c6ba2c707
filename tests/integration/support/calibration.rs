//! Helpers for the calibration tests (tests/calibrate_*.rs): a fresh directory per test, the
//! `dsloc` binary run from the repository, and a calibration fragment merged into
//! config/dsloc.toml and loaded.
//! (`crate::support::calibration`).
#![allow(dead_code)] // each test file uses its own part
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use dsloc::config::Config;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// An empty directory `dsloc-{tag}-{pid}-{name}` in the system's temporary directory: `tag`
/// names the test file, the process id keeps concurrent runs apart.
pub fn temp_dir(tag: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dsloc-{tag}-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `dsloc ARGS`, run from the repository's root, its output kept.
pub fn dsloc(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dsloc"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap()
}

/// config/dsloc.toml, the configuration the fragments are written for.
pub fn base_config_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("config/dsloc.toml")
}

/// config/dsloc.toml as a TOML table, to merge fragments into.
pub fn base_config_table() -> toml::Table {
    toml::from_str(&std::fs::read_to_string(base_config_path()).unwrap()).unwrap()
}

/// The table at `path` (e.g. `["calibration", "laser", "mount"]`) of the TOML `fragment` put
/// in `config` in place of its own.
pub fn merge_fragment(config: &mut toml::Table, fragment: &str, path: &[&str]) {
    let fragment: toml::Table = toml::from_str(fragment).unwrap();
    let (first, rest) = path.split_first().unwrap();
    let (mut to, mut from) = (&mut config[*first], &fragment[*first]);
    for key in rest {
        (to, from) = (&mut to[*key], &from[*key]);
    }
    *to = from.clone();
}

/// `config` loaded as the configuration at config/dsloc.toml (its relative paths from there).
pub fn load_config_table(config: &toml::Table) -> Config {
    Config::from_toml_str(&toml::to_string(config).unwrap(), &base_config_path()).unwrap()
}
