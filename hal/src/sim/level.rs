//! Ray casting for a level pinhole camera (no pitch, roll or distortion: the stereo pair).
//!
//! The rays of one image column are `P + y · down` with the same horizontal `P`, so their
//! plan-view crossings with the faces are computed once per column; a pixel only walks its
//! column's crossings for the first one whose face spans the ray's height there (or the
//! floor, or a cap). Results match [`RayCaster::cast`] up to rounding.

use super::raycast::{Hit, RayCaster, Surface};
use nalgebra::Vector3;

/// Where a column's plan ray crosses one face.
#[derive(Debug, Clone, Copy)]
struct Crossing {
    /// Plan distance below which no hit from this crossing can lie: the crossing's own for
    /// a side; for a back face (whose cap may be nearer) where the ray entered the object.
    key: f64,
    /// Ray parameter of the crossing, in units of the column's `P`.
    t: f64,
    /// Distance from the face's start point, mm.
    s_mm: f64,
    /// `|cos incidence| · |ray|`.
    cos_len: f64,
    bottom: f64,
    top: f64,
    face: u32,
    object: u32,
    front: bool,
    /// A back face whose `key` is where the ray entered the solid (see [`tighten_back_keys`]).
    entered: bool,
}

/// The crossings of every column of one level view.
#[derive(Debug)]
pub(crate) struct Columns {
    /// Per column: `P` (map z, y) and `|P|`.
    plan: Vec<[f64; 3]>,
    /// Column `c` holds `crossings[offsets[c]..offsets[c + 1]]`, by `key`.
    offsets: Vec<u32>,
    crossings: Vec<Crossing>,
}

impl Columns {
    /// The crossings of the plan rays `plans[c]` (map `[z, y]`, any non-zero length).
    pub(crate) fn new(caster: &RayCaster<'_>, plans: impl Iterator<Item = [f64; 2]>) -> Self {
        let mut out = Columns { plan: Vec::new(), offsets: vec![0], crossings: Vec::new() };
        for [px, py] in plans {
            let pn = (px * px + py * py).sqrt();
            out.plan.push([px, py, pn]);
            for e in caster.bin(px, py) {
                let denom = px * e.ey - py * e.ez;
                let tn = e.wz * e.ey - e.wy * e.ez;
                let un = e.wz * py - e.wy * px;
                // As the caster: t = tn / denom > 0 and u = un / denom in [0, 1].
                let eps = 1e-12 * pn;
                let ok = if denom > eps {
                    tn > 0.0 && un >= 0.0 && un <= denom
                } else if denom < -eps {
                    tn < 0.0 && un <= 0.0 && un >= denom
                } else {
                    false
                };
                if !ok {
                    continue;
                }
                let t = tn / denom;
                let (sz, sy) = (t * px - e.wz, t * py - e.wy);
                out.crossings.push(Crossing {
                    key: if e.front { t * pn } else { e.key },
                    t,
                    s_mm: (sz * sz + sy * sy).sqrt(),
                    cos_len: denom.abs() * e.inv_len,
                    bottom: e.bottom,
                    top: e.top,
                    face: e.face,
                    object: e.object,
                    front: e.front,
                    entered: false,
                });
            }
            let first = out.offsets.last().copied().unwrap_or(0) as usize;
            if let Some(col) = out.crossings.get_mut(first..) {
                tighten_back_keys(col);
                col.sort_by(|a, b| a.key.total_cmp(&b.key));
            }
            out.offsets.push(out.crossings.len() as u32);
        }
        out
    }

    /// The nearest hit of the ray `P + (0, 0, -y)` of column `col` and the ray's length.
    pub(crate) fn cast(&self, caster: &RayCaster<'_>, col: usize, y: f64) -> Option<(Hit, f64)> {
        let &[px, py, pn] = self.plan.get(col)?;
        let lo = self.offsets.get(col).copied().unwrap_or(0) as usize;
        let hi = self.offsets.get(col + 1).copied().unwrap_or(0) as usize;
        let o = caster.origin;
        let dir = Vector3::new(px, py, -y);
        let len = (pn * pn + y * y).sqrt();
        let mut best_t = f64::INFINITY;
        let mut best: Option<(Surface, f64, f64)> = None; // surface, |cos|·len, s_mm
        if -y < -1e-12 * len && o.z > 0.0 {
            best_t = o.z / y;
            best = Some((Surface::Floor, y, 0.0));
        }
        for c in self.crossings.get(lo..hi).unwrap_or(&[]) {
            if c.key > best_t * pn + 1e-6 {
                break;
            }
            if c.t >= best_t {
                continue;
            }
            let h = o.z - c.t * y;
            if c.front {
                if h >= c.bottom && h <= c.top {
                    best_t = c.t;
                    best = Some((Surface::Face(c.face as usize), c.cos_len, c.s_mm));
                }
            } else if (y > 0.0 && h < c.top && o.z > c.top)
                || (y < 0.0 && h > c.bottom && o.z < c.bottom)
            {
                // A cap point before the entry is outside the polygon: skip the polygon test.
                let cap = if y > 0.0 { c.top } else { c.bottom };
                if c.entered && (o.z - cap) / y * pn < c.key - 1e-6 {
                    continue;
                }
                // Leaving a solid below its top (or above its bottom): maybe through a cap.
                if let Some((t, (s, cz))) =
                    caster.test_caps(c.object as usize, &dir, c.t, h, best_t)
                {
                    best_t = t;
                    best = Some((s, cz, 0.0));
                }
            }
        }
        let (surface, cos_len, s) = best?;
        let point = o + dir * best_t;
        let (s_mm, h_mm) = match surface {
            Surface::Face(_) => (s, point.z),
            _ => (point.x, point.y),
        };
        let hit = Hit {
            distance_mm: best_t * len,
            point,
            surface,
            s_mm,
            h_mm,
            cos_incidence: (cos_len / len).abs().min(1.0),
        };
        Some((hit, len))
    }
}

/// A ray leaving a solid through a back face entered it through one of its sides nearer
/// (unless it starts inside, then the caster's bound stays): its cap hit cannot lie before.
fn tighten_back_keys(col: &mut [Crossing]) {
    for k in 0..col.len() {
        let Some(&back) = col.get(k) else { continue };
        if back.front {
            continue;
        }
        let entry = col
            .iter()
            .filter(|c| c.front && c.object == back.object && c.t < back.t)
            .map(|c| c.key)
            .fold(f64::INFINITY, f64::min);
        if let Some(c) = col.get_mut(k).filter(|_| entry.is_finite()) {
            c.key = c.key.max(entry);
            c.entered = true;
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use crate::geometry::Pose2;
    use crate::sim::render::world_from_camera;
    use crate::sim::world::World;

    #[test]
    fn columns_agree_with_the_caster() {
        let path =
            std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../config/worlds/lab.toml");
        let world = World::load(&path).unwrap();
        let rig = crate::sim::default_rig();
        let k = rig.stereo.left;
        let (mut same, mut total, mut caps) = (0, 0, 0);
        for pose in [Pose2::default(), Pose2::new(800.0, 300.0, 0.6), Pose2::new(200.0, 0.0, 3.1)] {
            let wfc = world_from_camera(&pose, &rig.stereo.left_mount.robot_from_camera());
            let caster = RayCaster::new(&world, wfc.translation.vector);
            let rot = wfc.rotation.to_rotation_matrix();
            let ray = |u: f64, y: f64| rot * Vector3::new((u - k.cx) / k.fx, y, 1.0);
            let cols = Columns::new(&caster, (0..640).map(|u| ray(f64::from(u), 0.0).xy().into()));
            for u in (0..640).step_by(3) {
                for v in (0..480).step_by(3) {
                    let y = (f64::from(v) - k.cy) / k.fy;
                    let d = ray(f64::from(u), y);
                    let want = caster.cast(&d.normalize());
                    let got = cols.cast(&caster, u as usize, y).map(|(h, _)| h);
                    total += 1;
                    caps += usize::from(matches!(want.map(|h| h.surface), Some(Surface::Top(_))));
                    let ok = match (want, got) {
                        (None, None) => true,
                        (Some(a), Some(b)) => {
                            a.surface == b.surface
                                && (a.distance_mm - b.distance_mm).abs() < 1e-6 * a.distance_mm
                                && (a.s_mm - b.s_mm).abs() < 1e-3
                                && (a.h_mm - b.h_mm).abs() < 1e-3
                                && (a.cos_incidence - b.cos_incidence).abs() < 1e-9
                        }
                        _ => false,
                    };
                    same += usize::from(ok);
                }
            }
        }
        assert!(caps > 100, "only {caps} cap hits checked");
        assert!(same as f64 >= 0.9995 * total as f64, "{same} of {total} agree");
    }
}
