//! ASCII PLY export of the maps: x = map Z (forward), y = map Y (left), z = up, mm.

use super::{FeatureMap, LaserMap, MapError};
use std::io::{BufWriter, Write};
use std::path::Path;

impl LaserMap {
    /// Write the map as an ASCII PLY point cloud, the points at height `height_mm` (the laser
    /// plane's height, or 0), each with its `count` of profile points.
    pub fn write_ply(&self, path: &Path, height_mm: f64) -> Result<(), MapError> {
        let what = format!("dsloc laser map, grid cell {} mm", self.cell_mm());
        let header = header(&what, self.len(), "count");
        write_file(path, |w| {
            w.write_all(header.as_bytes())?;
            for p in self.points() {
                let count = u32::try_from(p.count).unwrap_or(u32::MAX);
                writeln!(w, "{:.2} {:.2} {:.2} {count}", p.z_mm, p.y_mm, height_mm)?;
            }
            Ok(())
        })
    }
}

impl FeatureMap {
    /// Write the map as an ASCII PLY point cloud, each feature with its `observations`.
    pub fn write_ply(&self, path: &Path) -> Result<(), MapError> {
        let header = header("dsloc SIFT feature map", self.len(), "observations");
        write_file(path, |w| {
            w.write_all(header.as_bytes())?;
            for f in self.features() {
                let p = f.position_mm;
                writeln!(w, "{:.2} {:.2} {:.2} {}", p.x, p.y, p.z, f.observations)?;
            }
            Ok(())
        })
    }
}

/// The header of `vertices` points x, y, z (float) and `counter` (uint).
fn header(what: &str, vertices: usize, counter: &str) -> String {
    format!(
        "ply\nformat ascii 1.0\ncomment {what}; mm; x = map Z forward, y = map Y left, z = up\n\
         element vertex {vertices}\nproperty float x\nproperty float y\nproperty float z\n\
         property uint {counter}\nend_header\n"
    )
}

fn write_file(
    path: &Path,
    body: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<(), MapError> {
    let file = std::fs::File::create(path).map_err(|e| MapError::io(path, e))?;
    let mut w = BufWriter::new(file);
    body(&mut w).and_then(|()| w.flush()).map_err(|e| MapError::io(path, e))
}
