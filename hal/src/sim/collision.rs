//! Contact between the simulated robot's body and the world: where a move would hit.
//!
//! The body is a disc of `radius_mm` about the robot's origin, as tall as anything (heights are
//! ignored, as the worlds' own clearance rules ignore them). A move stops at the first point of
//! its path where the body comes within its radius of an object's outline (or inside a closed
//! one) while closing in. A body that something walked into may still move away from it, and a
//! turn in place always turns: the disc pivots about itself (the millimetre its centre shifts
//! with unequal wheels or backlash is scrubbed off against what it touches).

use super::base::partial;
use super::raycast::inside;
use super::world::World;
use crate::geometry::Pose2;

/// Centre travel below which a move is a turn in place, mm.
const PIVOT_MM: f64 = 5.0;

/// Path samples a millimetre of travel (and at least one); the contact between two samples is
/// found by bisection, so this only has to be fine enough not to step over a thin object.
const SAMPLES_PER_MM: f64 = 0.5;

/// The distance from `point` (`[z, y]`, mm) to the nearest face of `world` in plan view, mm;
/// 0 inside a closed object.
pub fn clearance_mm(world: &World, point: [f64; 2]) -> f64 {
    if world.objects.iter().any(|o| o.spec.closed && inside(&o.spec.polygon, point)) {
        return 0.0;
    }
    world.clearance_mm(point)
}

/// The fraction of `motion` (in the frame of `start`) after which a body of `radius_mm` first
/// touches the world, or `None` when the whole move is free.
pub fn contact_fraction(
    world: &World,
    radius_mm: f64,
    start: &Pose2,
    motion: &Pose2,
) -> Option<f64> {
    let travel = motion.z_mm.hypot(motion.y_mm);
    if radius_mm <= 0.0 || travel < PIVOT_MM {
        return None;
    }
    let at = |f: f64| {
        let p = start.compose(&partial(motion, f));
        clearance_mm(world, [p.z_mm, p.y_mm])
    };
    let n = (travel * SAMPLES_PER_MM).ceil().max(1.0) as usize;
    let (mut f0, mut c0) = (0.0, at(0.0));
    for k in 1..=n {
        let f1 = k as f64 / n as f64;
        let c1 = at(f1);
        if c1 < radius_mm && c1 < c0 {
            if c0 < radius_mm {
                // Already touching and closing in: it cannot move this way at all.
                return Some(f0);
            }
            return Some(bisect(f0, f1, |f| at(f) >= radius_mm));
        }
        (f0, c0) = (f1, c1);
    }
    None
}

/// The last fraction in `[free, hit]` where `is_free` holds, to a millionth of the move.
fn bisect(mut free: f64, mut hit: f64, is_free: impl Fn(f64) -> bool) -> f64 {
    while hit - free > 1e-6 {
        let mid = 0.5 * (free + hit);
        if is_free(mid) {
            free = mid;
        } else {
            hit = mid;
        }
    }
    free
}

#[cfg(test)]
mod tests;
