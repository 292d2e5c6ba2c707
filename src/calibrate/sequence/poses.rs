//! The poses file of a rotation sequence, `DIR/poses.csv`: the robot's odometry pose (map
//! frame, docs/frames.md) when each image was taken.
//!
//! ```text
//! name,z_mm,y_mm,theta_deg
//! 000.png,0,0,0
//! 001.png,0,0,15
//! ```
//!
//! The header line first; then one line per image: its file name, then Z (forward) and Y
//! (left) in mm and θ (counter-clockwise) in degrees. Blank lines and lines starting with `#`
//! are skipped.

use super::error::SequenceError;
use dsloc_hal::Pose2;
use std::path::Path;

/// The file name of the poses file in a sequence directory.
pub const POSES_FILE: &str = "poses.csv";

/// The header line of the poses file.
pub const POSES_HEADER: &str = "name,z_mm,y_mm,theta_deg";

/// One line of the poses file.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseLine {
    /// The image's file name.
    pub name: String,
    /// The robot's pose (world_from_robot), theta in radians.
    pub pose: Pose2,
    /// The line number in the file, from 1.
    pub line: usize,
}

/// Read the poses file `path`.
pub fn read_poses(path: &Path) -> Result<Vec<PoseLine>, SequenceError> {
    if !path.is_file() {
        return Err(SequenceError::MissingPoses { path: path.to_path_buf() });
    }
    let text = std::fs::read_to_string(path)
        .map_err(|source| SequenceError::Io { path: path.to_path_buf(), source })?;
    parse_poses(&text, path)
}

/// Parse the text of the poses file `path` (named in the errors).
pub fn parse_poses(text: &str, path: &Path) -> Result<Vec<PoseLine>, SequenceError> {
    let bad = |line: usize, reason: String| SequenceError::PosesLine {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty() && !l.starts_with('#'));
    let header = lines.next().ok_or_else(|| bad(1, format!("empty; expected `{POSES_HEADER}`")))?;
    let fields: Vec<&str> = header.1.split(',').map(str::trim).collect();
    if fields.join(",") != POSES_HEADER {
        return Err(bad(header.0, format!("header {:?}, expected `{POSES_HEADER}`", header.1)));
    }
    let mut out: Vec<PoseLine> = Vec::new();
    for (line, text) in lines {
        let fields: Vec<&str> = text.split(',').map(str::trim).collect();
        let [name, z, y, theta] = fields[..] else {
            return Err(bad(line, format!("{} fields, expected 4: {POSES_HEADER}", fields.len())));
        };
        if name.is_empty() {
            return Err(bad(line, "the image name is empty".into()));
        }
        let number = |key: &str, v: &str, limit: f64| {
            v.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite() && v.abs() <= limit)
                .ok_or_else(|| bad(line, format!("{key} {v:?} is not a number within ±{limit}")))
        };
        let (z, y) = (number("z_mm", z, 1e7)?, number("y_mm", y, 1e7)?);
        let theta = number("theta_deg", theta, 1e5)?;
        if let Some(first) = out.iter().find(|p| p.name == name) {
            return Err(bad(line, format!("{name} again (first on line {})", first.line)));
        }
        out.push(PoseLine {
            name: name.to_string(),
            pose: Pose2::new(z, y, theta.to_radians()),
            line,
        });
    }
    Ok(out)
}

/// The text of a poses file for `poses` (name, pose).
pub fn format_poses(poses: &[(String, Pose2)]) -> String {
    let mut s = format!("{POSES_HEADER}\n");
    for (name, p) in poses {
        // Enough digits to round-trip the simulator's poses to far below a µm.
        s += &format!("{name},{:.6},{:.6},{:.9}\n", p.z_mm, p.y_mm, p.theta_rad.to_degrees());
    }
    s
}

/// Write the poses file `path` for `poses` (name, pose).
pub fn write_poses(path: &Path, poses: &[(String, Pose2)]) -> Result<(), SequenceError> {
    std::fs::write(path, format_poses(poses))
        .map_err(|source| SequenceError::Io { path: path.to_path_buf(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn poses_round_trip_through_the_file_format() {
        let poses = vec![
            ("000.png".to_string(), Pose2::new(0.0, 0.0, 0.0)),
            ("001.png".to_string(), Pose2::new(300.5, -2.25, 15f64.to_radians())),
        ];
        let text = format!("# a comment\n\n{}", format_poses(&poses));
        let back = parse_poses(&text, Path::new("p.csv")).unwrap();
        assert_eq!(back.len(), 2);
        assert_eq!((back[1].name.as_str(), back[1].line), ("001.png", 5));
        assert!((back[1].pose.theta_rad - 15f64.to_radians()).abs() < 1e-12);
        assert!((back[1].pose.z_mm - 300.5).abs() < 1e-9);
    }

    #[test]
    fn bad_lines_are_named_by_file_and_line() {
        let cases = [
            ("", "p.csv:1: empty"),
            ("name,z,y,theta\n", "p.csv:1: header"),
            ("name,z_mm,y_mm,theta_deg\n000.png,0,0\n", "p.csv:2: 3 fields"),
            ("name,z_mm,y_mm,theta_deg\n000.png,0,0,0\n001.png,0,x,0\n", "p.csv:3: y_mm \"x\""),
            ("name,z_mm,y_mm,theta_deg\n000.png,0,0,0\n000.png,1,0,0\n", "first on line 2"),
            ("name,z_mm,y_mm,theta_deg\n,0,0,0\n", "p.csv:2: the image name is empty"),
            ("name,z_mm,y_mm,theta_deg\na.png,0,0,inf\n", "theta_deg \"inf\""),
        ];
        for (text, want) in cases {
            let e = parse_poses(text, Path::new("p.csv")).unwrap_err().to_string();
            assert!(e.contains(want), "{text:?}: {e}");
        }
    }
}
