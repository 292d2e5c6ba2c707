//! Line plots with error bars, panels side by side, as PNG: the curves of Figs. 5–7. Text
//! needs a TrueType font (as the map pictures); without one the curves are drawn alone.

use super::ExperimentError;
use crate::map::font_available;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// One point of a curve: its value and the half-height of its bar (0: none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlotPoint {
    pub x: f64,
    pub y: f64,
    pub spread: f64,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub name: String,
    pub rgb: [u8; 3],
    pub points: Vec<PlotPoint>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct PlotPanel {
    pub title: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Panels sharing the x axis's meaning.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub x_label: String,
    pub panels: Vec<PlotPanel>,
}

const PANEL_PX: (u32, u32) = (460, 420);

/// Draw `figure` into the PNG file `path`.
pub fn write_plot(path: &Path, figure: &Figure) -> Result<(), ExperimentError> {
    let fail = |e: &dyn std::fmt::Display| ExperimentError::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let n = u32::try_from(figure.panels.len()).ok().filter(|n| (1..=8).contains(n));
    let n = n.ok_or_else(|| fail(&"a plot needs 1 to 8 panels"))?;
    let root = BitMapBackend::new(path, (PANEL_PX.0 * n, PANEL_PX.1)).into_drawing_area();
    let text = font_available();
    draw(&root, figure, text).map_err(|e| fail(&e))?;
    root.present().map_err(|e| fail(&e))
}

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    figure: &Figure,
    text: bool,
) -> DrawResult<DB::ErrorType> {
    root.fill(&WHITE)?;
    let areas = root.split_evenly((1, figure.panels.len()));
    for (panel, area) in figure.panels.iter().zip(&areas) {
        let (xs, ys) = ranges(panel);
        let mut builder = ChartBuilder::on(area);
        builder.margin(12);
        if text {
            builder.caption(&panel.title, ("sans-serif", 18));
            builder.x_label_area_size(40).y_label_area_size(64);
        }
        let mut chart = builder.build_cartesian_2d(xs.clone(), ys.clone())?;
        if text {
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .x_desc(figure.x_label.as_str())
                .y_desc(panel.y_label.as_str())
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .draw()?;
        } else {
            let corners = [(xs.start, ys.start), (xs.end, ys.end)];
            chart.draw_series(std::iter::once(Rectangle::new(corners, BLACK.stroke_width(1))))?;
        }
        let cap = (xs.end - xs.start) * 0.008;
        for s in &panel.series {
            let [r, g, b] = s.rgb;
            let colour = RGBColor(r, g, b);
            let points: Vec<&PlotPoint> = s.points.iter().filter(|p| p.y.is_finite()).collect();
            let line = points.iter().map(|p| (p.x, p.y));
            chart
                .draw_series(std::iter::once(PathElement::new(
                    line.collect::<Vec<_>>(),
                    colour.stroke_width(2),
                )))?
                .label(s.name.as_str())
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 4), (x + 14, y + 4)], colour.filled())
                });
            chart
                .draw_series(points.iter().map(|p| Circle::new((p.x, p.y), 3, colour.filled())))?;
            let bars = points.iter().filter(|p| p.spread.is_finite() && p.spread > 0.0);
            chart.draw_series(bars.flat_map(|p| {
                let (lo, hi) = (p.y - p.spread, p.y + p.spread);
                [
                    vec![(p.x, lo), (p.x, hi)],
                    vec![(p.x - cap, lo), (p.x + cap, lo)],
                    vec![(p.x - cap, hi), (p.x + cap, hi)],
                ]
                .map(|l| PathElement::new(l, colour.stroke_width(1)))
            }))?;
        }
        if text && panel.series.len() > 1 {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()?;
        }
    }
    Ok(())
}

/// The x and y extent of a panel's finite points and bars, padded; 0 is always in y.
fn ranges(panel: &PlotPanel) -> (std::ops::Range<f64>, std::ops::Range<f64>) {
    let points = panel.series.iter().flat_map(|s| &s.points);
    let finite = points.filter(|p| p.x.is_finite() && p.y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 0.0f64);
    for p in finite {
        let spread = if p.spread.is_finite() { p.spread.abs() } else { 0.0 };
        (x0, x1) = (x0.min(p.x), x1.max(p.x));
        (y0, y1) = (y0.min(p.y - spread), y1.max(p.y + spread));
    }
    // No point, or one x: a unit range around it.
    if x0.partial_cmp(&x1) != Some(std::cmp::Ordering::Less) {
        (x0, x1) = if x0.is_finite() { (x0 - 1.0, x0 + 1.0) } else { (0.0, 1.0) };
    }
    if y0 == y1 {
        y1 = y0 + 1.0;
    }
    let (dx, dy) = ((x1 - x0) * 0.05, (y1 - y0) * 0.08);
    (x0 - dx..x1 + dx, y0 - dy..y1 + dy)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_hold_every_bar_and_zero() {
        let p = |x, y, spread| PlotPoint { x, y, spread };
        let series = Series {
            name: "a".into(),
            rgb: [0; 3],
            points: vec![p(1.0, 5.0, 2.0), p(3.0, f64::NAN, 0.0)],
        };
        let panel =
            PlotPanel { title: String::new(), y_label: String::new(), series: vec![series] };
        let (xs, ys) = ranges(&panel);
        assert!(xs.start < 1.0 && xs.end > 1.0, "{xs:?}");
        assert!(ys.start < 0.0 && ys.end > 7.0, "{ys:?}");
    }
}
