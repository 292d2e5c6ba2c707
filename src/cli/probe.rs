//! `dsloc probe`: what cameras and serial ports this machine has.

pub(super) fn run() -> anyhow::Result<()> {
    print!("{}", dsloc_hal::probe::report());
    Ok(())
}
