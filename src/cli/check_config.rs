//! `dsloc check-config`: validate a configuration file and nothing else.

use crate::config::Config;
use std::path::Path;

pub(super) fn run(path: &Path) -> anyhow::Result<()> {
    let config = Config::load(path)?;
    println!(
        "{}: ok (backend {:?}{})",
        path.display(),
        config.devices.backend,
        match config.devices.backend {
            crate::config::Backend::Sim => format!(", world {}", config.world_path().display()),
            crate::config::Backend::Linux => String::new(),
        }
    );
    Ok(())
}
