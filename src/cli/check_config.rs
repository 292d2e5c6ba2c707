//! `dsloc check-config`: validate a configuration file and nothing else.

use crate::config::{Backend, Config};
use std::path::Path;

pub(super) fn run(path: &Path) -> anyhow::Result<()> {
    let config = Config::load(path)?;
    match config.devices.backend {
        Backend::Sim => println!(
            "{}: ok (backend sim, world {})",
            path.display(),
            config.world_path().display()
        ),
        Backend::Linux => println!("{}: ok (backend linux)", path.display()),
    }
    Ok(())
}
