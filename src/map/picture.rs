//! Pictures of the maps in the manner of the paper's Fig. 9: panels side by side ("fusion",
//! "TrICP only", "SIFT only"), each with its laser map, feature map and trajectory, all drawn
//! to the same scale with equal aspect, PNG or SVG.
//!
//! Text (titles, axis labels, the legend) needs a TrueType font, read once from the usual
//! system places (Debian: fonts-dejavu-core); without one the pictures are drawn without text.

use super::frame::Frame;
use super::{FeatureMap, LaserMap, MapError};
use dsloc_hal::Pose2;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;
use std::sync::OnceLock;

/// One panel: a map built with one method, and the trajectory that built it.
#[derive(Debug, Clone)]
pub struct Panel<'a> {
    pub title: String,
    pub laser: &'a LaserMap,
    pub features: Option<&'a FeatureMap>,
    /// Map poses, in order.
    pub trajectory: Vec<Pose2>,
}

/// Size and colours of a picture.
#[derive(Debug, Clone, PartialEq)]
pub struct PictureStyle {
    /// Size of one panel, pixels (64..=4096 each); panels stand side by side.
    pub panel_width_px: u32,
    pub panel_height_px: u32,
    pub laser_rgb: [u8; 3],
    pub feature_rgb: [u8; 3],
    pub trajectory_rgb: [u8; 3],
    pub ground_truth_rgb: [u8; 3],
}

impl Default for PictureStyle {
    fn default() -> Self {
        PictureStyle {
            panel_width_px: 600,
            panel_height_px: 600,
            laser_rgb: [0, 70, 170],
            feature_rgb: [0, 160, 60],
            trajectory_rgb: [210, 30, 30],
            ground_truth_rgb: [140, 140, 140],
        }
    }
}

/// Draw `panels` side by side into `path`, PNG or SVG by its extension; `ground_truth`, if
/// given, is drawn dashed in every panel.
pub fn write_picture(
    path: &Path,
    panels: &[Panel<'_>],
    ground_truth: Option<&[Pose2]>,
    style: &PictureStyle,
) -> Result<(), MapError> {
    let sizes = [style.panel_width_px, style.panel_height_px];
    if sizes.iter().any(|s| !(64..=4096).contains(s)) {
        return Err(MapError::picture(path, "panel sizes must be in 64..=4096 pixels"));
    }
    let count = u32::try_from(panels.len()).ok().filter(|&n| (1..=16).contains(&n));
    let Some(count) = count else {
        return Err(MapError::picture(path, "needs 1..=16 panels"));
    };
    let size = (style.panel_width_px * count, style.panel_height_px);
    let text = font_available();
    let figure = Figure { panels, ground_truth, style, text };
    let extension = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("png") => {
            let root = BitMapBackend::new(path, size).into_drawing_area();
            figure.draw(&root).map_err(|e| MapError::picture(path, e))?;
            root.present().map_err(|e| MapError::picture(path, e))
        }
        Some("svg") => {
            let svg = figure.svg(size).map_err(|e| MapError::picture(path, e))?;
            std::fs::write(path, svg).map_err(|e| MapError::io(path, e))
        }
        _ => Err(MapError::picture(path, "unknown picture format: name it .png or .svg")),
    }
}

const FONT_FILES: [&str; 6] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
];

/// Whether a font is registered for "sans-serif"; looked for once per process.
pub(crate) fn font_available() -> bool {
    static FOUND: OnceLock<bool> = OnceLock::new();
    *FOUND.get_or_init(|| {
        let found = FONT_FILES.iter().any(|file| {
            let Ok(bytes) = std::fs::read(file) else { return false };
            // Registered fonts live as long as the process: leaked once, on success.
            let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
            plotters::style::register_font("sans-serif", FontStyle::Normal, bytes).is_ok()
        });
        if !found {
            tracing::warn!("no TrueType font found (fonts-dejavu-core): pictures have no text");
        }
        found
    })
}

const TITLE_PX: u32 = 34;
const MARGIN_PX: u32 = 12;
const TICK_PX: f64 = 14.0;

type DrawResult<E> = Result<(), DrawingAreaErrorKind<E>>;

pub(super) struct Figure<'a, 'p> {
    pub(super) panels: &'a [Panel<'p>],
    pub(super) ground_truth: Option<&'a [Pose2]>,
    pub(super) style: &'a PictureStyle,
    /// Draw titles, labels and legend (needs a registered font).
    pub(super) text: bool,
}

impl Figure<'_, '_> {
    pub(super) fn svg(&self, size: (u32, u32)) -> Result<String, String> {
        let mut svg = String::new();
        {
            let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
            self.draw(&root).map_err(|e| e.to_string())?;
            root.present().map_err(|e| e.to_string())?;
        }
        Ok(svg)
    }

    pub(super) fn draw<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> DrawResult<DB::ErrorType> {
        root.fill(&WHITE)?;
        let areas = root.split_evenly((1, self.panels.len()));
        let mut frame: Option<Frame> = None;
        for (i, (panel, area)) in self.panels.iter().zip(&areas).enumerate() {
            let body = if self.text {
                let (top, body) = area.split_vertically(TITLE_PX);
                let (w, h) = top.dim_in_pixel();
                let font = ("sans-serif", 20).into_font().color(&BLACK);
                let centred = font.pos(Pos::new(HPos::Center, VPos::Center));
                top.draw_text(&panel.title, &centred, (w as i32 / 2, h as i32 / 2))?;
                body
            } else {
                area.clone()
            };
            let frame = match &frame {
                Some(f) => f.clone(),
                None => {
                    let plot = self.builder(&body).build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
                    let size = plot.plotting_area().dim_in_pixel();
                    frame.insert(Frame::fit(self.extent(), size)).clone()
                }
            };
            self.draw_panel(&body, panel, &frame, i == 0)?;
        }
        Ok(())
    }

    fn builder<'b, DB: DrawingBackend>(
        &self,
        area: &'b DrawingArea<DB, Shift>,
    ) -> ChartBuilder<'b, 'b, DB> {
        let mut builder = ChartBuilder::on(area);
        builder.margin(MARGIN_PX);
        if self.text {
            builder.x_label_area_size(36).y_label_area_size(64);
        }
        builder
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &Panel<'_>,
        frame: &Frame,
        legend: bool,
    ) -> DrawResult<DB::ErrorType> {
        let rgb = |[r, g, b]: [u8; 3]| RGBColor(r, g, b);
        let (laser, feature) = (rgb(self.style.laser_rgb), rgb(self.style.feature_rgb));
        let (trajectory, truth) =
            (rgb(self.style.trajectory_rgb), rgb(self.style.ground_truth_rgb));
        let mut chart = self.builder(area).build_cartesian_2d(frame.z.clone(), frame.y.clone())?;
        if self.text {
            let label = |v: &f64| format!("{v:.0}");
            chart
                .configure_mesh()
                .disable_mesh()
                .x_desc("Z forward (mm)")
                .y_desc("Y left (mm)")
                .label_style(("sans-serif", 12))
                .axis_desc_style(("sans-serif", 14))
                .x_label_formatter(&label)
                .y_label_formatter(&label)
                .draw()?;
        }
        chart.draw_series(
            frame.grid_lines().map(|l| PathElement::new(l, RGBColor(228, 228, 228))),
        )?;
        let corners = [(frame.z.start, frame.y.start), (frame.z.end, frame.y.end)];
        chart.draw_series(std::iter::once(Rectangle::new(corners, BLACK.stroke_width(1))))?;
        let swatch = |c: RGBColor| {
            move |(x, y): (i32, i32)| Rectangle::new([(x, y - 4), (x + 12, y + 4)], c.filled())
        };

        // Features first, small and light, so the laser map (the obstacles) stays visible.
        if let Some(features) = panel.features {
            let dots = features
                .features()
                .map(|f| Circle::new((f.position_mm.x, f.position_mm.y), 1, feature.filled()));
            chart.draw_series(dots)?.label("SIFT feature map").legend(swatch(feature));
        }
        let dots = panel.laser.points().map(|p| Circle::new((p.z_mm, p.y_mm), 2, laser.filled()));
        chart.draw_series(dots)?.label("laser map").legend(swatch(laser));
        if let Some(truth_poses) = self.ground_truth {
            let line = truth_poses.iter().map(|p| (p.z_mm, p.y_mm));
            let dashed = DashedPathElement::new(line, 6, 5, truth.stroke_width(2));
            chart.draw_series(std::iter::once(dashed))?.label("ground truth").legend(swatch(truth));
            let marks =
                truth_poses.iter().map(|p| Circle::new((p.z_mm, p.y_mm), 3, truth.stroke_width(1)));
            chart.draw_series(marks)?;
        }
        let line = panel.trajectory.iter().map(|p| (p.z_mm, p.y_mm)).collect::<Vec<_>>();
        chart
            .draw_series(std::iter::once(PathElement::new(line, trajectory.stroke_width(2))))?
            .label("trajectory")
            .legend(swatch(trajectory));
        let tick = TICK_PX * frame.mm_per_px;
        let ticks = panel.trajectory.iter().map(|p| {
            let (s, c) = p.theta_rad.sin_cos();
            let tip = (p.z_mm + tick * c, p.y_mm + tick * s);
            PathElement::new(vec![(p.z_mm, p.y_mm), tip], trajectory.stroke_width(2))
        });
        chart.draw_series(ticks)?;
        let marks =
            panel.trajectory.iter().map(|p| Circle::new((p.z_mm, p.y_mm), 3, trajectory.filled()));
        chart.draw_series(marks)?;
        if legend && self.text {
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperLeft)
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .draw()?;
        }
        Ok(())
    }

    /// Every map point and pose of the figure, map `(z, y)`.
    fn extent(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let xy = |p: &Pose2| (p.z_mm, p.y_mm);
        self.panels
            .iter()
            .flat_map(move |panel| {
                let laser = panel.laser.points().map(|p| (p.z_mm, p.y_mm));
                let features = panel.features.into_iter().flat_map(|m| m.features());
                let features = features.map(|f| (f.position_mm.x, f.position_mm.y));
                laser.chain(features).chain(panel.trajectory.iter().map(xy))
            })
            .chain(self.ground_truth.into_iter().flatten().map(xy))
    }
}
