//! Calibration chessboards in the world: flat boards with a full 3-D pose, drawn by the cameras
//! with the square pattern evaluated analytically, and lit by the laser line where the laser
//! plane meets them (for `dsloc calibrate laser`).
//!
//! The board frame is a camera-like frame: x along the board's columns, y along its rows,
//! z the board's normal, pointing away from a viewer who sees the pattern as laid out (top-left
//! square black). With all angles zero the board stands upright facing the robot at the start
//! pose: x is map −y (right), y is map −up (down) and z is map +z. Yaw, pitch and roll turn it
//! as [`Mount`] turns a camera. Corner `(i, j)` (i along x, j along y) lies at board
//! `((i − (cols − 1) / 2) · square, (j − (rows − 1) / 2) · square, 0)`: the origin is the
//! centre of the inner-corner grid.

use super::aruco;
use super::geometry::{Hit, Surface};
use crate::geometry::Mount;
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

/// A chessboard as written in the world file (`[[boards]]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoardSpec {
    /// Free text, for messages.
    #[serde(default)]
    pub name: String,
    /// Inner corners along the board's x axis (squares: `cols + 1`).
    pub cols: u32,
    /// Inner corners along the board's y axis (squares: `rows + 1`).
    pub rows: u32,
    /// Side of one square, mm.
    pub square_mm: f64,
    /// White border around the squares, mm (default: one square).
    #[serde(default)]
    pub margin_mm: Option<f64>,
    /// Centre of the inner-corner grid, map `[z, y, up]`, mm.
    pub center_mm: [f64; 3],
    /// Turn of the board's normal to the left (about the vertical), degrees.
    #[serde(default)]
    pub yaw_deg: f64,
    /// Tilt of the board's normal downwards, degrees.
    #[serde(default)]
    pub pitch_deg: f64,
    /// Turn of the pattern about its normal, degrees.
    #[serde(default)]
    pub roll_deg: f64,
    /// Gray level of the black squares (default 30).
    #[serde(default = "default_black")]
    pub black: f64,
    /// Gray level of the white squares and the margin (default 220).
    #[serde(default = "default_white")]
    pub white: f64,
    /// A ChArUco board: the side of the ArUco markers (dictionary `DICT_4X4_50`) centred in
    /// the white squares, mm; none for a plain chessboard.
    #[serde(default)]
    pub marker_mm: Option<f64>,
}

fn default_black() -> f64 {
    30.0
}

fn default_white() -> f64 {
    220.0
}

impl BoardSpec {
    /// A `cols × rows` chessboard of `square_mm` squares, upright at the map origin (a
    /// caller places it), with the default margin and gray levels.
    pub fn chessboard(cols: u32, rows: u32, square_mm: f64) -> BoardSpec {
        BoardSpec {
            name: "board".into(),
            cols,
            rows,
            square_mm,
            margin_mm: None,
            center_mm: [0.0; 3],
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            roll_deg: 0.0,
            black: default_black(),
            white: default_white(),
            marker_mm: None,
        }
    }

    /// The first problem with this board as `(key, reason)`, the key under `key`.
    pub fn problem(&self, key: &str) -> Option<(String, String)> {
        let err = |k: &str, r: String| Some((format!("{key}.{k}"), r));
        if !(2..=100).contains(&self.cols) {
            return err("cols", format!("{} inner corners: must be within 2..=100", self.cols));
        }
        if !(2..=100).contains(&self.rows) {
            return err("rows", format!("{} inner corners: must be within 2..=100", self.rows));
        }
        if !(self.square_mm.is_finite() && self.square_mm >= 1.0 && self.square_mm <= 1000.0) {
            return err("square_mm", format!("{} must be within 1..=1000 mm", self.square_mm));
        }
        let margin = self.margin();
        if !(margin.is_finite() && (0.0..=1000.0).contains(&margin)) {
            return err("margin_mm", format!("{margin} must be within 0..=1000 mm"));
        }
        if let Some(j) = self.center_mm.iter().position(|v| !(v.is_finite() && v.abs() <= 1e7)) {
            return err(&format!("center_mm[{j}]"), "must be finite, within 10 km".into());
        }
        for (k, v) in [("yaw_deg", self.yaw_deg), ("pitch_deg", self.pitch_deg)] {
            if !(v.is_finite() && v.abs() <= 360.0) {
                return err(k, format!("{v} must be within -360..=360 degrees"));
            }
        }
        if !(self.roll_deg.is_finite() && self.roll_deg.abs() <= 360.0) {
            return err("roll_deg", format!("{} must be within -360..=360 degrees", self.roll_deg));
        }
        for (k, v) in [("black", self.black), ("white", self.white)] {
            if !(0.0..=255.0).contains(&v) {
                return err(k, format!("{v} is a gray level and must be within 0..=255"));
            }
        }
        if self.black >= self.white {
            return err("white", format!("{} must be above black = {}", self.white, self.black));
        }
        if let Some(m) = self.marker_mm {
            if !(m.is_finite() && m >= 0.2 * self.square_mm && m <= 0.9 * self.square_mm) {
                return err(
                    "marker_mm",
                    format!("{m} must be within 0.2..=0.9 × square_mm = {}", self.square_mm),
                );
            }
            let markers = aruco::marker_count(self.cols + 1, self.rows + 1);
            if markers > aruco::DICT_4X4_50.len() {
                return err(
                    "marker_mm",
                    format!(
                        "a {}x{} (cols x rows) ChArUco board has {markers} markers; the \
                         simulator draws DICT_4X4_50, which has 50",
                        self.cols, self.rows
                    ),
                );
            }
        }
        None
    }

    fn margin(&self) -> f64 {
        self.margin_mm.unwrap_or(self.square_mm)
    }

    /// The rotation taking board-frame vectors into the map frame.
    pub fn rotation(&self) -> Matrix3<f64> {
        let mount = Mount {
            position_mm: self.center_mm,
            yaw_deg: self.yaw_deg,
            pitch_deg: self.pitch_deg,
            roll_deg: self.roll_deg,
        };
        *mount.rotation().matrix()
    }

    /// Inner corner `(i, j)` in the map frame, `[z, y, up]` mm.
    pub fn corner(&self, i: u32, j: u32) -> Vector3<f64> {
        let s = self.square_mm;
        let a = (f64::from(i) - f64::from(self.cols.saturating_sub(1)) / 2.0) * s;
        let b = (f64::from(j) - f64::from(self.rows.saturating_sub(1)) / 2.0) * s;
        Vector3::from(self.center_mm) + self.rotation() * Vector3::new(a, b, 0.0)
    }
}

/// A board prepared for ray casting.
#[derive(Debug, Clone, PartialEq)]
pub struct Board {
    /// The board as written.
    pub spec: BoardSpec,
    /// Board axes x, y and normal in map coordinates (columns of the rotation).
    axes: [Vector3<f64>; 3],
    /// Half extents of the square pattern and of the whole board (with margin), mm.
    half_pattern: [f64; 2],
    half_board: [f64; 2],
}

impl Board {
    /// Prepare a validated board.
    pub fn new(spec: BoardSpec) -> Board {
        let r = spec.rotation();
        let axes = [r.column(0).into_owned(), r.column(1).into_owned(), r.column(2).into_owned()];
        let s = spec.square_mm;
        let half_pattern = [f64::from(spec.cols + 1) * s / 2.0, f64::from(spec.rows + 1) * s / 2.0];
        let m = spec.margin();
        let half_board = [half_pattern[0] + m, half_pattern[1] + m];
        Board { spec, axes, half_pattern, half_board }
    }

    /// Where the unit ray from `origin` along `dir` meets the board, nearer than `max_t`:
    /// `(t, a, b, |cos incidence|)` with `(a, b)` board coordinates from the grid centre.
    fn intersect(
        &self,
        origin: &Vector3<f64>,
        dir: &Vector3<f64>,
        max_t: f64,
    ) -> Option<(f64, f64, f64, f64)> {
        let n = &self.axes[2];
        let denom = dir.dot(n);
        if denom.abs() < 1e-9 {
            return None;
        }
        let rel = Vector3::from(self.spec.center_mm) - origin;
        let t = rel.dot(n) / denom;
        if !(t > 1e-6 && t < max_t) {
            return None;
        }
        let p = dir * t - rel;
        let (a, b) = (p.dot(&self.axes[0]), p.dot(&self.axes[1]));
        (a.abs() <= self.half_board[0] && b.abs() <= self.half_board[1]).then_some((
            t,
            a,
            b,
            denom.abs(),
        ))
    }

    /// The board's gray level at board `(a, b)`, box-filtered over `footprint_mm`.
    pub(crate) fn value(&self, a: f64, b: f64, footprint_mm: f64) -> f32 {
        let (black, white) = (self.spec.black, self.spec.white);
        let [wa, wb] = self.half_pattern;
        if a.abs() > wa + footprint_mm || b.abs() > wb + footprint_mm {
            return white as f32;
        }
        let s = self.spec.square_mm;
        // Darkness is (1 + qa·qb) / 2 inside the pattern and 0 outside: with the pattern's
        // indicators ia, ib it is (ia·ib + (qa·ia)·(qb·ib)) / 2, and each factor is separable,
        // so the box filter over the footprint is exact.
        let (ia, qa) = filtered_pattern(a + wa, 2.0 * wa, s, footprint_mm);
        let (ib, qb) = filtered_pattern(b + wb, 2.0 * wb, s, footprint_mm);
        let mut dark = 0.5 * (ia * ib + qa * qb);
        if let Some(m) = self.spec.marker_mm {
            dark += self.marker_darkness(a + wa, b + wb, m, footprint_mm);
        }
        (white - (white - black) * dark) as f32
    }

    /// The dark share of the markers over the box of side `w` centred on pattern coordinates
    /// `(u, v)` (from the top-left of the squares): the exact overlap with each dark cell.
    fn marker_darkness(&self, u: f64, v: f64, m: f64, w: f64) -> f64 {
        let s = self.spec.square_mm;
        let (squares_x, squares_y) = (self.spec.cols + 1, self.spec.rows + 1);
        let cell = m / f64::from(aruco::MARKER_CELLS);
        let inset = (s - m) / 2.0;
        let w = w.max(1e-6 * s);
        let (u0, u1, v0, v1) = (u - w / 2.0, u + w / 2.0, v - w / 2.0, v + w / 2.0);
        // The squares the box touches, clamped to the board.
        let span = |lo: f64, hi: f64, n: u32| {
            let first = (lo / s).floor().max(0.0) as u32;
            let last = (hi / s).floor().min(f64::from(n) - 1.0);
            (first, if last < 0.0 { None } else { Some(last as u32) })
        };
        let overlap = |lo: f64, hi: f64, a: f64, b: f64| (hi.min(b) - lo.max(a)).max(0.0);
        let ((x0, x1), (y0, y1)) = (span(u0, u1, squares_x), span(v0, v1, squares_y));
        let (Some(x1), Some(y1)) = (x1, y1) else { return 0.0 };
        let mut dark_area = 0.0;
        for (x, y) in (y0..=y1).flat_map(|y| (x0..=x1).map(move |x| (x, y))) {
            let Some(id) = aruco::marker_id(x, y, squares_x) else { continue };
            let (ox, oy) = (f64::from(x) * s + inset, f64::from(y) * s + inset);
            for row in 0..aruco::MARKER_CELLS {
                let top = oy + f64::from(row) * cell;
                let oyv = overlap(v0, v1, top, top + cell);
                if oyv == 0.0 {
                    continue;
                }
                for col in 0..aruco::MARKER_CELLS {
                    let left = ox + f64::from(col) * cell;
                    let oxv = overlap(u0, u1, left, left + cell);
                    if oxv > 0.0 && aruco::marker_cell_dark(id, col, row) {
                        dark_area += oxv * oyv;
                    }
                }
            }
        }
        dark_area / (w * w)
    }
}

/// Over a box of width `w` centred on `x`, the average of the indicator of `[0, len]` and of
/// the square wave of half-period `s` (+1 on `[0, s)`, −1 on `[s, 2s)`, ...) cut to `[0, len]`:
/// differences of their integrals (a ramp and a triangle wave) at the clamped box ends.
fn filtered_pattern(x: f64, len: f64, s: f64, w: f64) -> (f64, f64) {
    let triangle = |x: f64| s - ((x.rem_euclid(2.0 * s)) - s).abs();
    if w < 1e-6 * s {
        let inside = (0.0..=len).contains(&x);
        let wave = if x.rem_euclid(2.0 * s) < s { 1.0 } else { -1.0 };
        return if inside { (1.0, wave) } else { (0.0, 0.0) };
    }
    let (lo, hi) = ((x - w / 2.0).clamp(0.0, len), (x + w / 2.0).clamp(0.0, len));
    ((hi - lo) / w, (triangle(hi) - triangle(lo)) / w)
}

/// The hit on the nearest board along the unit ray, if it is nearer than `world_hit`.
pub(crate) fn nearer_board_hit(
    boards: &[Board],
    origin: &Vector3<f64>,
    dir: &Vector3<f64>,
    world_hit: Option<Hit>,
) -> Option<Hit> {
    let mut best = world_hit;
    let mut best_t = world_hit.map_or(f64::INFINITY, |h| h.distance_mm);
    for (i, board) in boards.iter().enumerate() {
        if let Some((t, a, b, cos)) = board.intersect(origin, dir, best_t) {
            best_t = t;
            best = Some(Hit {
                distance_mm: t,
                point: origin + dir * t,
                surface: Surface::Board(i),
                s_mm: a,
                h_mm: b,
                cos_incidence: cos.min(1.0),
            });
        }
    }
    best
}

#[cfg(test)]
mod tests;

/// Whether a board lies between `origin` and `target` (map frame), nearer than the target by
/// more than `tolerance_mm`: the camera does not see a laser spot hidden behind a board.
pub(crate) fn board_blocks(
    boards: &[Board],
    origin: &Vector3<f64>,
    target: &Vector3<f64>,
    tolerance_mm: f64,
) -> bool {
    let d = target - origin;
    let dist = d.norm();
    if dist < 1e-9 {
        return false;
    }
    let dir = d / dist;
    boards.iter().any(|b| b.intersect(origin, &dir, dist - tolerance_mm).is_some())
}
