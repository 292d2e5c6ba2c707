//! `dsloc probe`: what cameras and serial ports this machine has.

pub(super) fn run() -> anyhow::Result<()> {
    let videos = dsloc_hal::probe::video_devices();
    if videos.is_empty() {
        println!("V4L2 devices: none (no /dev/video*)");
    } else {
        println!("V4L2 devices:");
        for v in &videos {
            println!("{v}");
        }
    }
    let ports = dsloc_hal::probe::serial_ports();
    if ports.is_empty() {
        println!("serial ports: none");
    } else {
        println!("serial ports:");
        for p in &ports {
            println!("{p}");
        }
    }
    Ok(())
}
