//! Line fitting, split-and-merge and corners of one unbroken piece of profile.

use super::ProfileParams;
use crate::laser::{Corner, ProfilePoint, Segment};

/// A total-least-squares line: centroid, unit direction (along the points' order) and the rms
/// orthogonal residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Line {
    pub centre: [f64; 2],
    pub dir: [f64; 2],
    pub rms: f64,
}

/// The TLS line through `pts` (at least two points with some extent), or `None`.
pub(super) fn fit(pts: &[ProfilePoint]) -> Option<Line> {
    let (first, last) = (pts.first()?, pts.last()?);
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return None;
    }
    let mz = pts.iter().map(|p| p.z_mm).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.y_mm).sum::<f64>() / n;
    let (mut szz, mut syy, mut szy) = (0.0, 0.0, 0.0);
    for p in pts {
        let (dz, dy) = (p.z_mm - mz, p.y_mm - my);
        szz += dz * dz;
        syy += dy * dy;
        szy += dz * dy;
    }
    if szz + syy <= 1e-12 {
        return None;
    }
    let phi = 0.5 * (2.0 * szy).atan2(szz - syy);
    let mut dir = [phi.cos(), phi.sin()];
    if dir[0] * (last.z_mm - first.z_mm) + dir[1] * (last.y_mm - first.y_mm) < 0.0 {
        dir = [-dir[0], -dir[1]];
    }
    // The residual along the normal: the smaller eigenvalue of the scatter matrix.
    let (c, s) = (dir[0], dir[1]);
    let across = s * s * szz + c * c * syy - 2.0 * s * c * szy;
    Some(Line { centre: [mz, my], dir, rms: (across.max(0.0) / n).sqrt() })
}

/// Distance of `p` from the chord `a`–`b` (from `a` when they coincide).
fn chord_distance(p: &ProfilePoint, a: &ProfilePoint, b: &ProfilePoint) -> f64 {
    let (dz, dy) = (b.z_mm - a.z_mm, b.y_mm - a.y_mm);
    let len = dz.hypot(dy);
    let (pz, py) = (p.z_mm - a.z_mm, p.y_mm - a.y_mm);
    if len < 1e-9 {
        return pz.hypot(py);
    }
    (pz * dy - py * dz).abs() / len
}

/// Index ranges (inclusive, neighbours sharing their boundary point) of the straight pieces of
/// `pts[first..=last]`: split at the point farthest from the chord while it is farther than
/// `split_mm`, then merge neighbours whose union still fits one line within `merge_rms_mm`.
pub(super) fn split_and_merge(
    pts: &[ProfilePoint],
    first: usize,
    last: usize,
    params: &ProfileParams,
) -> Vec<(usize, usize)> {
    let mut done = Vec::new();
    let mut todo = vec![(first, last)];
    while let Some((a, b)) = todo.pop() {
        let (Some(pa), Some(pb)) = (pts.get(a), pts.get(b)) else { continue };
        let far = (a + 1..b)
            .filter_map(|i| pts.get(i).map(|p| (i, chord_distance(p, pa, pb))))
            .max_by(|x, y| x.1.total_cmp(&y.1));
        match far {
            Some((k, d)) if d > params.split_mm => {
                // Pushed in reverse so that pieces come out in order.
                todo.push((k, b));
                todo.push((a, k));
            }
            _ => done.push((a, b)),
        }
    }
    merge(pts, done, params.merge_rms_mm)
}

/// Merge, cheapest first, neighbouring pieces whose union fits one line within `max_rms`.
fn merge(
    pts: &[ProfilePoint],
    mut pieces: Vec<(usize, usize)>,
    max_rms: f64,
) -> Vec<(usize, usize)> {
    loop {
        let best = pieces
            .windows(2)
            .enumerate()
            .filter_map(|(i, w)| {
                let (a, b) = (w.first()?.0, w.get(1)?.1);
                let rms = fit(pts.get(a..=b)?)?.rms;
                (rms <= max_rms).then_some((i, rms))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1));
        let Some((i, _)) = best else { return pieces };
        let end = pieces.get(i + 1).map(|p| p.1);
        if let (Some(p), Some(end)) = (pieces.get_mut(i), end) {
            p.1 = end;
        }
        pieces.remove(i + 1);
    }
}

/// The segments of one piece (those with enough points) and the corners between consecutive
/// ones.
pub(super) fn segments_and_corners(
    pts: &[ProfilePoint],
    first: usize,
    last: usize,
    params: &ProfileParams,
    segments: &mut Vec<Segment>,
    corners: &mut Vec<Corner>,
) {
    let mut prev: Option<(Line, usize)> = None;
    for (a, b) in split_and_merge(pts, first, last, params) {
        if b + 1 - a < params.min_segment_points.max(2) {
            continue;
        }
        let Some(line) = pts.get(a..=b).and_then(fit) else { continue };
        segments.push(Segment { first: a, last: b, rms_mm: line.rms });
        if let Some((before, end)) = prev {
            if let Some(c) = corner(&before, pts.get(end), &line, pts.get(a), params) {
                corners.push(c);
            }
        }
        prev = Some((line, b));
    }
}

/// The corner between lines `a` (ending at point `a_end`) and `b` (starting at `b_start`), if
/// they turn by at least the minimum angle and meet near both ends (otherwise it is a step, an
/// occlusion, not a corner).
fn corner(
    a: &Line,
    a_end: Option<&ProfilePoint>,
    b: &Line,
    b_start: Option<&ProfilePoint>,
    params: &ProfileParams,
) -> Option<Corner> {
    let (ea, sb) = (a_end?, b_start?);
    let cos = (a.dir[0] * b.dir[0] + a.dir[1] * b.dir[1]).clamp(-1.0, 1.0);
    let angle = cos.acos();
    if angle < params.min_corner_angle_deg.to_radians() {
        return None;
    }
    let cross = a.dir[0] * b.dir[1] - a.dir[1] * b.dir[0];
    let at = if cross.abs() < 0.05 {
        // Nearly parallel (or folding back): the shared end stands for the corner.
        [0.5 * (ea.z_mm + sb.z_mm), 0.5 * (ea.y_mm + sb.y_mm)]
    } else {
        // centre_a + s·dir_a = centre_b + t·dir_b, solved for s.
        let (dz, dy) = (b.centre[0] - a.centre[0], b.centre[1] - a.centre[1]);
        let s = (dz * b.dir[1] - dy * b.dir[0]) / cross;
        [a.centre[0] + s * a.dir[0], a.centre[1] + s * a.dir[1]]
    };
    let near =
        |p: &ProfilePoint| (p.z_mm - at[0]).hypot(p.y_mm - at[1]) <= params.corner_max_offset_mm;
    (near(ea) && near(sb)).then_some(Corner { z_mm: at[0], y_mm: at[1], angle_rad: angle })
}
