//! Ray casting against the world from one origin.
//!
//! Every ray of a render leaves the camera centre, so the faces are binned once by the azimuth
//! interval they cover as seen from there, and a ray tests only its bin. Within a bin, faces are
//! sorted by their plan distance from the origin, so the search stops at the first face farther
//! than the best hit so far (often the floor). Points are map `[z, y, up]` in mm.

use super::geometry::point_segment_distance;
pub use super::geometry::{Hit, Surface};
use super::world::World;
use nalgebra::Vector3;

/// Number of azimuth bins (in pseudo-angle, which is monotonic in the angle and cheap).
const BINS: usize = 720;

/// A world prepared for rays from one origin.
#[derive(Debug)]
pub struct RayCaster<'w> {
    pub(super) world: &'w World,
    pub(super) origin: Vector3<f64>,
    /// Bin `b` holds `items[offsets[b]..offsets[b + 1]]`, nearest first.
    offsets: Vec<u32>,
    items: Vec<Entry>,
}

/// A face as one origin sees it, copied into each of its bins (contiguous, no indirection).
#[derive(Debug, Clone, Copy)]
pub(super) struct Entry {
    /// Plan distance below which no hit on this face (or its object's caps) can lie.
    pub(super) key: f64,
    /// Start point relative to the origin, and the edge vector.
    pub(super) wz: f64,
    pub(super) wy: f64,
    pub(super) ez: f64,
    pub(super) ey: f64,
    pub(super) inv_len: f64,
    pub(super) bottom: f64,
    pub(super) top: f64,
    pub(super) face: u32,
    pub(super) object: u32,
    /// Open polyline face, or the side of a solid facing the origin: a hit is a side hit.
    /// Otherwise a solid's back face, kept only to find the caps the ray came through.
    pub(super) front: bool,
}
/// Pseudo-angle of a plan direction in [0, 4): monotonic in atan2, opposite directions 2 apart.
fn pseudo_angle(dz: f64, dy: f64) -> f64 {
    let s = dz.abs() + dy.abs();
    if s == 0.0 {
        return 0.0;
    }
    let p = dy / s; // in [-1, 1]
    if dz >= 0.0 {
        if p < 0.0 {
            p + 4.0
        } else {
            p
        }
    } else {
        2.0 - p
    }
}

fn bin_of(pa: f64) -> usize {
    ((pa * (BINS as f64 / 4.0)) as usize).min(BINS - 1)
}

impl<'w> RayCaster<'w> {
    /// Bin the world's faces as seen from `origin` (map `[z, y, up]`, mm).
    pub fn new(world: &'w World, origin: Vector3<f64>) -> Self {
        let o = [origin.x, origin.y];
        // Closed objects sort by their nearest face, so caps (inside the polygon) are never
        // cut off by the early exit.
        let mut obj_dist = vec![f64::INFINITY; world.objects.len()];
        for f in &world.faces {
            let d = point_segment_distance(o, f.a, f.b);
            if let Some(x) = obj_dist.get_mut(f.object) {
                *x = x.min(d);
            }
        }
        let mut bins: Vec<Vec<Entry>> = vec![Vec::new(); BINS];
        for (i, f) in world.faces.iter().enumerate() {
            let own = point_segment_distance(o, f.a, f.b);
            let (wz, wy) = (f.a[0] - o[0], f.a[1] - o[1]);
            let front = f.outward.is_none_or(|n| wz * n[0] + wy * n[1] < 0.0);
            // A back face matters only when a cap can be seen: from above the top or below
            // the bottom.
            if !front && origin.z <= f.top_mm && (origin.z >= f.bottom_mm || f.bottom_mm <= 0.0) {
                continue;
            }
            let key = if f.outward.is_some() {
                obj_dist.get(f.object).copied().unwrap_or(own)
            } else {
                own
            };
            let item = Entry {
                key,
                wz,
                wy,
                ez: f.b[0] - f.a[0],
                ey: f.b[1] - f.a[1],
                inv_len: 1.0 / f.length_mm,
                bottom: f.bottom_mm,
                top: f.top_mm,
                face: i as u32,
                object: f.object as u32,
                front,
            };
            if own < 1e-6 {
                bins.iter_mut().for_each(|b| b.push(item));
                continue;
            }
            let pa = pseudo_angle(wz, wy);
            let pb = pseudo_angle(f.b[0] - o[0], f.b[1] - o[1]);
            // The segment subtends less than π, i.e. less than 2 in pseudo-angle.
            let (mut lo, mut span) = (pa, (pb - pa).rem_euclid(4.0));
            if span > 2.0 {
                lo = pb;
                span = 4.0 - span;
            }
            let first = bin_of(lo);
            let count = bin_of(span.min(2.0)) + 2; // one bin of slack on each side
            for k in 0..=count {
                bins[(first + BINS - 1 + k) % BINS].push(item);
            }
        }
        let mut offsets = Vec::with_capacity(BINS + 1);
        let mut items = Vec::new();
        offsets.push(0);
        for mut b in bins {
            b.sort_by(|x, y| x.key.total_cmp(&y.key));
            items.extend(b);
            offsets.push(items.len() as u32);
        }
        RayCaster { world, origin, offsets, items }
    }

    /// The origin the rays leave from.
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// The nearest hit along the unit direction `dir`; `None` for the sky.
    pub fn cast(&self, dir: &Vector3<f64>) -> Option<Hit> {
        self.cast_within(dir, f64::INFINITY)
    }

    /// As [`cast`](Self::cast), ignoring anything farther than `max_mm`.
    pub fn cast_within(&self, dir: &Vector3<f64>, max_mm: f64) -> Option<Hit> {
        let o = self.origin;
        let mut best_t = max_mm;
        let mut best: Option<(Surface, f64)> = None; // surface and its cos_incidence
        if dir.z < -1e-12 && o.z > 0.0 {
            let t = -o.z / dir.z;
            if t < best_t {
                best_t = t;
                best = Some((Surface::Floor, -dir.z));
            }
        }
        let plan = (dir.x * dir.x + dir.y * dir.y).sqrt(); // hypot is slow and no safer here
        if plan > 1e-12 {
            for e in self.bin(dir.x, dir.y) {
                if e.key > best_t * plan + 1e-6 {
                    break;
                }
                if let Some((t, s)) = self.test_face(e, dir, best_t) {
                    best_t = t;
                    best = Some(s);
                }
            }
        }
        let (surface, cos) = best?;
        let point = o + dir * best_t;
        let (s_mm, h_mm) = match surface {
            Surface::Face(i) => match self.world.faces.get(i) {
                Some(f) => {
                    let (sz, sy) = (point.x - f.a[0], point.y - f.a[1]);
                    ((sz * sz + sy * sy).sqrt(), point.z)
                }
                None => (0.0, 0.0),
            },
            _ => (point.x, point.y),
        };
        Some(Hit {
            distance_mm: best_t,
            point,
            surface,
            s_mm,
            h_mm,
            cos_incidence: cos.abs().min(1.0),
        })
    }

    /// The faces a ray with plan direction `(dz, dy)` may meet, nearest key first.
    pub(super) fn bin(&self, dz: f64, dy: f64) -> &[Entry] {
        let bin = bin_of(pseudo_angle(dz, dy));
        let lo = self.offsets.get(bin).copied().unwrap_or(0) as usize;
        let hi = self.offsets.get(bin + 1).copied().unwrap_or(0) as usize;
        self.items.get(lo..hi).unwrap_or(&[])
    }

    /// The hit on entry `e`'s face (side or cap) nearer than `best_t`.
    #[inline]
    fn test_face(
        &self,
        e: &Entry,
        dir: &Vector3<f64>,
        best_t: f64,
    ) -> Option<(f64, (Surface, f64))> {
        let denom = dir.x * e.ey - dir.y * e.ez;
        let tn = e.wz * e.ey - e.wy * e.ez;
        let un = e.wz * dir.y - e.wy * dir.x;
        // t = tn / denom > 0 and u = un / denom in [0, 1], without dividing first.
        let ok = if denom > 1e-12 {
            tn > 0.0 && un >= 0.0 && un <= denom
        } else if denom < -1e-12 {
            tn < 0.0 && un <= 0.0 && un >= denom
        } else {
            false
        };
        if !ok {
            return None;
        }
        let t = tn / denom;
        if t >= best_t {
            return None;
        }
        let h = self.origin.z + t * dir.z;
        if e.front {
            let cos = (dir.x * e.ey - dir.y * e.ez).abs() * e.inv_len;
            return (h >= e.bottom && h <= e.top)
                .then_some((t, (Surface::Face(e.face as usize), cos)));
        }
        self.test_caps(e.object as usize, dir, t, h, best_t)
    }

    /// The ray leaves object `oi` at `t_out` (height `h_out`): did it come through a cap?
    /// Distances are in units of `|dir|`, which need not be 1; the cosine returned is `dir.z`.
    pub(super) fn test_caps(
        &self,
        oi: usize,
        dir: &Vector3<f64>,
        t_out: f64,
        h_out: f64,
        best_t: f64,
    ) -> Option<(f64, (Surface, f64))> {
        let obj = self.world.objects.get(oi)?;
        let o = self.origin;
        let (cap, surface) = if dir.z < 0.0 && h_out < obj.spec.top_mm && o.z > obj.spec.top_mm {
            (obj.spec.top_mm, Surface::Top(oi))
        } else if dir.z > 0.0 && h_out > obj.spec.bottom_mm && o.z < obj.spec.bottom_mm {
            (obj.spec.bottom_mm, Surface::Bottom(oi))
        } else {
            return None;
        };
        let t = (cap - o.z) / dir.z;
        if t <= 1e-6 || t >= t_out || t >= best_t {
            return None;
        }
        let p = [o.x + t * dir.x, o.y + t * dir.y];
        inside(&obj.spec.polygon, p).then_some((t, (surface, dir.z)))
    }

    /// Whether `target` (map `[z, y, up]`) is seen from the origin: nothing nearer than it,
    /// up to `tolerance_mm`, on the way.
    pub fn sees(&self, target: &Vector3<f64>, tolerance_mm: f64) -> bool {
        let d = target - self.origin;
        let dist = d.norm();
        if dist < 1e-9 {
            return true;
        }
        self.cast_within(&(d / dist), dist - tolerance_mm).is_none()
    }
}

/// Crossing-number point-in-polygon test.
pub(super) fn inside(poly: &[[f64; 2]], p: [f64; 2]) -> bool {
    let mut c = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        if (a[1] > p[1]) != (b[1] > p[1])
            && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
        {
            c = !c;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pseudo_angle_is_monotonic_and_antipodal() {
        let mut prev = -1.0;
        for k in 0..3600 {
            let a = k as f64 * std::f64::consts::TAU / 3600.0 + 1e-6;
            let p = pseudo_angle(a.cos(), a.sin());
            let q = pseudo_angle(-a.cos(), -a.sin());
            assert!(((q - p).rem_euclid(4.0) - 2.0).abs() < 1e-9);
            assert!(p > prev, "{k}: {p} after {prev}");
            prev = p;
        }
    }

    #[test]
    fn point_in_polygon() {
        let sq = [[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]];
        assert!(inside(&sq, [5.0, 5.0]));
        assert!(!inside(&sq, [15.0, 5.0]));
    }
}
