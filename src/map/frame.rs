//! The common frame of the picture panels: coordinate ranges with equal mm per pixel along
//! both axes, and round grid lines.

use std::ops::Range;

/// Smallest extent shown, mm, so a map of one point still has a scale.
const MIN_SPAN_MM: f64 = 1000.0;

/// What a panel's plotting area shows: map Z across, map Y up, mm.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Frame {
    pub(super) z: Range<f64>,
    pub(super) y: Range<f64>,
    pub(super) mm_per_px: f64,
}

impl Frame {
    /// The ranges that hold every finite `(z, y)` of `points` with a margin, at equal mm per
    /// pixel on both axes, for a plotting area of `w` × `h` pixels.
    pub(super) fn fit(points: impl Iterator<Item = (f64, f64)>, (w, h): (u32, u32)) -> Frame {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for (z, y) in points.filter(|(z, y)| z.is_finite() && y.is_finite()) {
            lo = [lo[0].min(z), lo[1].min(y)];
            hi = [hi[0].max(z), hi[1].max(y)];
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([0.0; 2], [0.0; 2]);
        }
        let centre = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let span = |k: usize| ((hi[k] - lo[k]) * 1.08).max(MIN_SPAN_MM);
        let (w, h) = (f64::from(w.max(1)), f64::from(h.max(1)));
        let mm_per_px = (span(0) / w).max(span(1) / h);
        let (half_z, half_y) = (mm_per_px * w / 2.0, mm_per_px * h / 2.0);
        Frame {
            z: centre[0] - half_z..centre[0] + half_z,
            y: centre[1] - half_y..centre[1] + half_y,
            mm_per_px,
        }
    }

    /// Grid lines at a round spacing (about eight across the wider axis), each two points.
    pub(super) fn grid_lines(&self) -> impl Iterator<Item = Vec<(f64, f64)>> {
        let span = (self.z.end - self.z.start).max(self.y.end - self.y.start);
        let raw = span / 8.0;
        let unit = 10f64.powf(raw.log10().floor());
        let step =
            [1.0, 2.0, 2.5, 5.0, 10.0].iter().map(|m| m * unit).find(|s| *s >= raw).unwrap_or(raw);
        let at = move |r: &Range<f64>| {
            let first = (r.start / step).ceil() as i64;
            let last = (r.end / step).floor() as i64;
            (first..=last).map(move |k| k as f64 * step)
        };
        let (z, y) = (self.z.clone(), self.y.clone());
        let vertical = at(&z).map(move |v| vec![(v, y.start), (v, y.end)]);
        let (z, y) = (self.z.clone(), self.y.clone());
        vertical.chain(at(&y).map(move |v| vec![(z.start, v), (z.end, v)]))
    }
}

#[cfg(test)]
mod tests {
    use super::Frame;

    #[test]
    fn equal_scale_on_both_axes_and_everything_inside() {
        let f = Frame::fit([(0.0, -1500.0), (4500.0, 1500.0)].into_iter(), (500, 400));
        let per_px = |r: &std::ops::Range<f64>, px: f64| (r.end - r.start) / px;
        assert!((per_px(&f.z, 500.0) - per_px(&f.y, 400.0)).abs() < 1e-9);
        assert!(f.z.start < 0.0 && f.z.end > 4500.0 && f.y.start < -1500.0 && f.y.end > 1500.0);
        let lines = f.grid_lines().count();
        assert!((8..=24).contains(&lines), "{lines} grid lines");
        // Nothing finite: a 1 m square about the origin.
        let empty = Frame::fit([(f64::NAN, 0.0)].into_iter(), (100, 100));
        assert_eq!((empty.z, empty.y), (-500.0..500.0, -500.0..500.0));
    }
}
