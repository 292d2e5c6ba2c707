//! `dsloc check-config`: validate a configuration file and nothing else.

use crate::config::{Backend, Config, Purpose};
use std::path::Path;

pub(super) fn run(path: &Path) -> anyhow::Result<()> {
    let config = Config::load_for(path, Purpose::Run)?;
    let mut details = match config.devices.backend {
        Backend::Sim => format!("backend sim, world {}", config.world_path().display()),
        Backend::Linux => "backend linux".to_string(),
    };
    if !config.include.is_empty() {
        let files: Vec<String> =
            config.include.iter().map(|f| config.resolve(f).display().to_string()).collect();
        details += &format!("; merged {}", files.join(", "));
    }
    println!("{}: ok ({details})", path.display());
    Ok(())
}
