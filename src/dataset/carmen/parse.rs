//! One CARMEN message line into its fields. Errors are plain messages; the caller adds the file
//! and the line number.

use super::{LaserScan, OdomReading, ScanKind};
use dsloc_hal::Pose2;
use std::f64::consts::{PI, TAU};

/// Fallback beam limit for FLASER, which carries no maximum range: SICK scanners report
/// "no return" as about 81.9 m, so anything at or beyond 80 m is not a hit.
pub(super) const FLASER_MAX_RANGE_M: f64 = 80.0;

/// The largest `max_range` a ROBOTLASER1 line may give, m: far beyond any laser scanner's.
const MAX_RANGE_BOUND_M: f64 = 10_000.0;

/// The whitespace-separated fields of one line, read left to right.
pub(super) struct Fields<'a> {
    kind: &'static str,
    tokens: Vec<&'a str>,
    next: usize,
    /// What the whole line should hold, for the "line ends early" message.
    layout: String,
}

impl<'a> Fields<'a> {
    /// The fields after the message name.
    pub fn new(kind: &'static str, rest: &'a str, layout: &str) -> Self {
        Fields { kind, tokens: rest.split_whitespace().collect(), next: 0, layout: layout.into() }
    }

    fn take(&mut self, name: &str) -> Result<&'a str, String> {
        let t = self.tokens.get(self.next).copied().ok_or_else(|| {
            format!(
                "{}: line ends after {} field(s), `{name}` missing (expected {})",
                self.kind,
                self.tokens.len(),
                self.layout
            )
        })?;
        self.next += 1;
        Ok(t)
    }

    /// The next field as a finite number.
    pub fn number(&mut self, name: &str) -> Result<f64, String> {
        let field = self.next + 2; // 1-based, after the message name
        let t = self.take(name)?;
        match t.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => Err(format!(
                "{}: field {field} (`{name}`): expected a finite number, found {t:?}",
                self.kind
            )),
        }
    }

    /// The next field as a count of following values (a non-negative integer).
    pub fn count(&mut self, name: &str) -> Result<usize, String> {
        let field = self.next + 2;
        let t = self.take(name)?;
        let n = t.parse::<usize>().map_err(|_| {
            format!("{}: field {field} (`{name}`): expected a count, found {t:?}", self.kind)
        })?;
        // Guard the allocation: a count can never exceed the fields left on the line.
        let left = self.tokens.len() - self.next;
        if n > left {
            return Err(format!(
                "{}: `{name}` = {n}, but only {left} field(s) follow (line truncated?)",
                self.kind
            ));
        }
        Ok(n)
    }

    /// The next field as a number of magnitude at most `bound` (an angle, a range): beyond, it
    /// is junk, and the beam angles or points made of it would not be finite.
    pub fn bounded(&mut self, name: &str, bound: f64) -> Result<f64, String> {
        let field = self.next + 2;
        let v = self.number(name)?;
        if v.abs() > bound {
            return Err(format!(
                "{}: field {field} (`{name}`): {v:e} is beyond ±{bound}",
                self.kind
            ));
        }
        Ok(v)
    }

    /// `n` numbers named `name[i]`.
    pub fn numbers(&mut self, name: &str, n: usize) -> Result<Vec<f64>, String> {
        (0..n).map(|i| self.number(&format!("{name}[{i}]"))).collect()
    }

    /// A pose `x y theta` (metres, radians) as a dsloc pose (mm; Z = x, Y = y).
    pub fn pose(&mut self, prefix: &str) -> Result<Pose2, String> {
        let x = self.number(&format!("{prefix}x"))?;
        let y = self.number(&format!("{prefix}y"))?;
        let theta = self.number(&format!("{prefix}theta"))?;
        let pose = Pose2::new(x * 1000.0, y * 1000.0, theta);
        if !(pose.z_mm.is_finite() && pose.y_mm.is_finite()) {
            return Err(format!(
                "{}: `{prefix}x` {x:e} m or `{prefix}y` {y:e} m is out of range",
                self.kind
            ));
        }
        Ok(pose)
    }

    /// Skip a field whatever it holds (the host name).
    pub fn skip(&mut self, name: &str) -> Result<(), String> {
        self.take(name).map(|_| ())
    }

    /// Fail if fields are left over: the count at the start of the line was wrong.
    pub fn end(&self) -> Result<(), String> {
        let extra = self.tokens.len().saturating_sub(self.next);
        if extra == 0 {
            Ok(())
        } else {
            Err(format!(
                "{}: {extra} field(s) more than expected ({}; a wrong count?)",
                self.kind, self.layout
            ))
        }
    }
}

/// `timestamp host logger_timestamp`, the tail of every message; returns the first.
fn stamp(f: &mut Fields) -> Result<f64, String> {
    let t = f.number("timestamp")?;
    f.skip("host")?;
    f.number("logger_timestamp")?;
    Ok(t)
}

/// `FLASER n r1..rn x y theta odom_x odom_y odom_theta timestamp host logger_timestamp`.
pub(super) fn flaser(rest: &str, line: usize, mount: Pose2) -> Result<LaserScan, String> {
    let layout = "n, n ranges, x y theta odom_x odom_y odom_theta timestamp host logger_timestamp";
    let mut f = Fields::new("FLASER", rest, layout);
    let n = f.count("n")?;
    let ranges_m = f.numbers("range", n)?;
    let laser_pose = f.pose("")?;
    let odom_pose = f.pose("odom_")?;
    let timestamp = stamp(&mut f)?;
    f.end()?;
    let (start_angle_rad, angular_resolution_rad) = flaser_beams(n);
    Ok(LaserScan {
        line,
        kind: ScanKind::Flaser,
        timestamp,
        start_angle_rad,
        angular_resolution_rad,
        max_range_m: FLASER_MAX_RANGE_M,
        ranges_m,
        laser_pose,
        odom_pose,
        mount,
        odom_readings_before: 0,
    })
}

/// FLASER beams span the half plane in front, right to left, starting at −90°. An odd count
/// includes both ends (181 → 1°, 361 → 0.5°, the last beam at +90°); an even count leaves the
/// last step out (180 → 1°, the last beam at +89°), as the Intel and Freiburg logs have it.
pub(super) fn flaser_beams(n: usize) -> (f64, f64) {
    let steps = if n % 2 == 1 { n.saturating_sub(1) } else { n };
    let res = if steps == 0 { 0.0 } else { std::f64::consts::PI / steps as f64 };
    (-std::f64::consts::FRAC_PI_2, res)
}

/// `ROBOTLASER1 laser_type start_angle fov angular_res max_range accuracy remission_mode n
/// ranges num_remissions remissions laser_pose(3) robot_pose(3) tv rv forward_safety
/// side_safety turn_axis timestamp host logger_timestamp`.
pub(super) fn robotlaser1(rest: &str, line: usize) -> Result<LaserScan, String> {
    let layout = "laser_type start_angle fov angular_res max_range accuracy remission_mode, \
                  n, n ranges, m, m remissions, laser pose (3), robot pose (3), tv rv \
                  forward_safety side_safety turn_axis timestamp host logger_timestamp";
    let mut f = Fields::new("ROBOTLASER1", rest, layout);
    f.number("laser_type")?;
    let start_angle_rad = f.bounded("start_angle", TAU)?;
    f.bounded("fov", TAU)?;
    let angular_resolution_rad = f.bounded("angular_res", PI)?;
    let max_range_m = f.bounded("max_range", MAX_RANGE_BOUND_M)?;
    f.number("accuracy")?;
    f.number("remission_mode")?;
    let n = f.count("num_readings")?;
    let ranges_m = f.numbers("range", n)?;
    let m = f.count("num_remissions")?;
    f.numbers("remission", m)?;
    let laser_pose = f.pose("laser_pose_")?;
    let odom_pose = f.pose("robot_pose_")?;
    for name in ["tv", "rv", "forward_safety", "side_safety", "turn_axis"] {
        f.number(name)?;
    }
    let timestamp = stamp(&mut f)?;
    f.end()?;
    // Both poses come from the same source, so they differ by the laser's mounting.
    let mount = odom_pose.between(&laser_pose);
    Ok(LaserScan {
        line,
        kind: ScanKind::RobotLaser1,
        timestamp,
        start_angle_rad,
        angular_resolution_rad,
        max_range_m: if max_range_m > 0.0 { max_range_m } else { FLASER_MAX_RANGE_M },
        ranges_m,
        laser_pose,
        odom_pose,
        mount,
        odom_readings_before: 0,
    })
}

/// `ODOM x y theta tv rv accel timestamp host logger_timestamp`.
pub(super) fn odom(rest: &str, line: usize, first: bool) -> Result<OdomReading, String> {
    let layout = "x y theta tv rv accel timestamp host logger_timestamp";
    let mut f = Fields::new("ODOM", rest, layout);
    let pose = f.pose("")?;
    for name in ["tv", "rv", "accel"] {
        f.number(name)?;
    }
    let timestamp = stamp(&mut f)?;
    f.end()?;
    Ok(OdomReading { line, timestamp, pose, reanchor: !first && timestamp == 0.0 })
}

/// `PARAM robot_frontlaser_offset VALUE ...`: the FLASER laser's offset ahead of the robot
/// centre, m; `None` for any other parameter.
pub(super) fn frontlaser_offset(rest: &str) -> Result<Option<f64>, String> {
    let mut it = rest.split_whitespace();
    if it.next() != Some("robot_frontlaser_offset") {
        return Ok(None);
    }
    let v = it.next().unwrap_or("");
    match v.parse::<f64>() {
        Ok(x) if x.abs() <= MAX_RANGE_BOUND_M => Ok(Some(x)),
        _ => Err(format!("PARAM robot_frontlaser_offset: expected metres, found {v:?}")),
    }
}
