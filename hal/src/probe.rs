//! What devices this machine has: V4L2 capture devices with their formats, serial ports.
//! This is what `dsloc probe` prints, to help write the configuration.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use v4l::capability::Flags;
use v4l::Device;

use crate::v4l2::formats::formats_of;
pub use crate::v4l2::formats::{FormatInfo, FrameSizeInfo};
use crate::v4l2::guarded;

/// One /dev/video* node and what its driver says about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VideoDeviceInfo {
    /// The node, e.g. /dev/video0.
    pub path: PathBuf,
    /// Stable names pointing at it (/dev/v4l/by-id/..., /dev/v4l/by-path/...).
    pub links: Vec<PathBuf>,
    /// Kernel driver, e.g. "uvcvideo".
    pub driver: String,
    /// Card (camera) name.
    pub card: String,
    /// Bus location, e.g. "usb-0000:00:14.0-1".
    pub bus: String,
    /// Whether this node captures video (UVC cameras also have a metadata node).
    pub capture: bool,
    /// Capture formats with their frame sizes.
    pub formats: Vec<FormatInfo>,
    /// Why the node could not be queried, if it could not.
    pub error: Option<String>,
}

/// One serial port, for the wheel controller.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SerialPortInfo {
    /// Port name, e.g. /dev/ttyUSB0.
    pub name: String,
    /// What kind of port it is.
    pub kind: SerialPortKind,
}

/// What a serial port is attached to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SerialPortKind {
    /// A USB adapter.
    Usb {
        /// USB vendor id.
        vid: u16,
        /// USB product id.
        pid: u16,
        /// Manufacturer string, if the device has one.
        manufacturer: Option<String>,
        /// Product string, if the device has one.
        product: Option<String>,
        /// Serial number, if the device has one.
        serial_number: Option<String>,
    },
    /// A PCI card.
    Pci,
    /// A Bluetooth link.
    Bluetooth,
    /// Anything else (on-board UARTs, pseudo terminals).
    Other,
}

/// All /dev/video* nodes, in numeric order; nodes that cannot be queried are listed with the
/// error. Empty when the machine has none.
pub fn video_devices() -> Vec<VideoDeviceInfo> {
    video_devices_at(
        Path::new("/dev"),
        &[Path::new("/dev/v4l/by-id"), Path::new("/dev/v4l/by-path")],
    )
}

fn video_devices_at(dev_dir: &Path, link_dirs: &[&Path]) -> Vec<VideoDeviceInfo> {
    let Ok(entries) = std::fs::read_dir(dev_dir) else {
        return Vec::new();
    };
    let mut nodes: BTreeMap<u32, PathBuf> = BTreeMap::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let index =
            name.to_str().and_then(|n| n.strip_prefix("video")).and_then(|n| n.parse().ok());
        if let Some(index) = index {
            nodes.insert(index, entry.path());
        }
    }
    let links = symlinks(link_dirs);
    nodes
        .into_values()
        .map(|path| {
            let target = std::fs::canonicalize(&path).unwrap_or_else(|_| path.clone());
            let links =
                links.iter().filter(|(_, t)| *t == target).map(|(l, _)| l.clone()).collect();
            query(path, links)
        })
        .collect()
}

/// (link, canonical target) for every entry of the link directories.
fn symlinks(dirs: &[&Path]) -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    for dir in dirs {
        let Ok(entries) = std::fs::read_dir(dir) else {
            continue;
        };
        for entry in entries.flatten() {
            if let Ok(target) = std::fs::canonicalize(entry.path()) {
                out.push((entry.path(), target));
            }
        }
    }
    out.sort();
    out
}

fn query(path: PathBuf, links: Vec<PathBuf>) -> VideoDeviceInfo {
    let mut info = VideoDeviceInfo {
        path,
        links,
        driver: String::new(),
        card: String::new(),
        bus: String::new(),
        capture: false,
        formats: Vec::new(),
        error: None,
    };
    let caps = Device::with_path(&info.path)
        .and_then(|dev| Ok((guarded("VIDIOC_QUERYCAP", || dev.query_caps())?, dev)));
    match caps {
        Ok((caps, dev)) => {
            info.driver = caps.driver;
            info.card = caps.card;
            info.bus = caps.bus;
            info.capture = caps.capabilities.contains(Flags::VIDEO_CAPTURE);
            if info.capture {
                match formats_of(&dev) {
                    Ok(formats) => info.formats = formats,
                    Err(e) => info.error = Some(format!("formats: {e}")),
                }
            }
        }
        Err(e) => info.error = Some(e.to_string()),
    }
    info
}

/// All serial ports the operating system reports; empty (with a logged warning) when it
/// cannot list them.
pub fn serial_ports() -> Vec<SerialPortInfo> {
    match serialport::available_ports() {
        Ok(ports) => ports
            .into_iter()
            .map(|p| SerialPortInfo {
                name: p.port_name,
                kind: match p.port_type {
                    serialport::SerialPortType::UsbPort(u) => SerialPortKind::Usb {
                        vid: u.vid,
                        pid: u.pid,
                        manufacturer: u.manufacturer,
                        product: u.product,
                        serial_number: u.serial_number,
                    },
                    serialport::SerialPortType::PciPort => SerialPortKind::Pci,
                    serialport::SerialPortType::BluetoothPort => SerialPortKind::Bluetooth,
                    serialport::SerialPortType::Unknown => SerialPortKind::Other,
                },
            })
            .collect(),
        Err(e) => {
            tracing::warn!("cannot list serial ports: {e}");
            Vec::new()
        }
    }
}

/// The whole probe report: video devices, then serial ports.
pub fn report() -> String {
    let mut out = String::from("V4L2 devices:\n");
    let videos = video_devices();
    if videos.is_empty() {
        out.push_str("  (none)\n");
    }
    for v in videos {
        for line in v.to_string().lines() {
            out.push_str(&format!("  {line}\n"));
        }
    }
    out.push_str("Serial ports:\n");
    let ports = serial_ports();
    if ports.is_empty() {
        out.push_str("  (none)\n");
    }
    for p in ports {
        out.push_str(&format!("  {p}\n"));
    }
    out
}

impl fmt::Display for VideoDeviceInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.path.display())?;
        if !self.driver.is_empty() || !self.card.is_empty() {
            let role = if self.capture { "capture" } else { "not a capture node" };
            write!(f, ": {} '{}' ({}), {role}", self.driver, self.card, self.bus)?;
        }
        if let Some(e) = &self.error {
            write!(f, ": error: {e}")?;
        }
        for link in &self.links {
            write!(f, "\n  = {}", link.display())?;
        }
        for format in &self.formats {
            write!(f, "\n  {format}")?;
        }
        Ok(())
    }
}

impl fmt::Display for SerialPortInfo {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: ", self.name)?;
        match &self.kind {
            SerialPortKind::Usb { vid, pid, manufacturer, product, serial_number } => {
                write!(f, "USB {vid:04x}:{pid:04x}")?;
                for s in [product, manufacturer].into_iter().flatten() {
                    write!(f, " {s}")?;
                }
                if let Some(s) = serial_number {
                    write!(f, " (serial {s})")?;
                }
                Ok(())
            }
            SerialPortKind::Pci => f.write_str("PCI"),
            SerialPortKind::Bluetooth => f.write_str("Bluetooth"),
            SerialPortKind::Other => f.write_str("other"),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;

    #[test]
    fn unreadable_nodes_are_listed_with_their_error() {
        let dir = tempfile::tempdir().unwrap();
        let links = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("video10"), b"").unwrap();
        std::fs::write(dir.path().join("video2"), b"").unwrap();
        std::fs::write(dir.path().join("videos"), b"").unwrap();
        std::os::unix::fs::symlink(dir.path().join("video2"), links.path().join("usb-cam"))
            .unwrap();
        let found = video_devices_at(dir.path(), &[links.path()]);
        let names: Vec<_> = found.iter().map(|d| d.path.file_name().unwrap().to_owned()).collect();
        assert_eq!(names, ["video2", "video10"]);
        assert!(found.iter().all(|d| d.error.is_some() && !d.capture));
        assert_eq!(found[0].links, [links.path().join("usb-cam")]);
        let text = found[0].to_string();
        assert!(text.contains("video2: error:") && text.contains("usb-cam"), "{text}");
    }

    #[test]
    fn a_missing_dev_dir_gives_an_empty_list() {
        assert!(video_devices_at(Path::new("/nonexistent-dev"), &[]).is_empty());
    }
}
