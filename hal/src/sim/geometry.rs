//! The geometry the world, its check, the boards and the ray caster share (kept apart so that
//! none of them imports another for it): what a ray hits, and plan-view primitives on map
//! `[z, y]` points in mm. The robot's calibration types are `crate::geometry`.

use nalgebra::Vector3;

/// What a ray hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Surface {
    /// The floor (height 0).
    Floor,
    /// A vertical face, by index into [`World::faces`](super::world::World::faces).
    Face(usize),
    /// The top cap of a closed object, by index into
    /// [`World::objects`](super::world::World::objects).
    Top(usize),
    /// The bottom cap of a closed object raised off the floor.
    Bottom(usize),
    /// A calibration chessboard, by index into [`World::boards`](super::world::World::boards);
    /// its surface coordinates are the board's `(x, y)` from the centre of the corner grid.
    /// The cameras see boards and the laser lights them.
    Board(usize),
}

/// The nearest intersection of a ray with the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Distance from the origin along the (unit) ray, mm.
    pub distance_mm: f64,
    /// The hit point, map `[z, y, up]`, mm.
    pub point: Vector3<f64>,
    /// The surface hit.
    pub surface: Surface,
    /// Surface coordinates: `(s, h)` on a face, map `(z, y)` on the floor and caps.
    pub s_mm: f64,
    /// See `s_mm`.
    pub h_mm: f64,
    /// |cos| of the angle between the ray and the surface normal.
    pub cos_incidence: f64,
}

/// The signed area (shoelace formula): positive for a counter-clockwise polygon (z right, y up).
pub(crate) fn signed_area(poly: &[[f64; 2]]) -> f64 {
    let n = poly.len();
    (0..n)
        .map(|i| {
            let (a, b) = (poly[i], poly[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// Distance from `p` to the segment `a`–`b`.
pub(crate) fn point_segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (ez, ey) = (b[0] - a[0], b[1] - a[1]);
    let len2 = ez * ez + ey * ey;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * ez + (p[1] - a[1]) * ey) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - t * ez).hypot(p[1] - a[1] - t * ey)
}
