//! Chessboard corners at sub-pixel precision.

use super::error::{cv, DetectionError};
use dsloc_hal::GrayImage;
use opencv::core::{Point2f, Size, TermCriteria, TermCriteria_Type, ToInputArray, Vector};
use opencv::prelude::*;

/// The inner corners of a `cols × rows` chessboard in `image`, row by row as OpenCV orders
/// them, refined to sub-pixel precision; `None` when the board is not found.
pub fn find_corners(
    image: &GrayImage,
    cols: u32,
    rows: u32,
) -> Result<Option<Vector<Point2f>>, DetectionError> {
    let mat =
        Mat::new_rows_cols_with_data(image.height() as i32, image.width() as i32, image.as_slice())
            .map_err(cv("Mat"))?;
    let pattern = Size::new(cols as i32, rows as i32);
    let mut corners = Vector::<Point2f>::new();
    let flags =
        opencv::calib3d::CALIB_CB_ADAPTIVE_THRESH | opencv::calib3d::CALIB_CB_NORMALIZE_IMAGE;
    let found = opencv::calib3d::find_chessboard_corners(&mat, pattern, &mut corners, flags)
        .map_err(cv("findChessboardCorners"))?;
    if !found || corners.len() != (cols * rows) as usize {
        return Ok(None);
    }
    // The window must stay inside one square: half the smallest corner spacing, 2..=11 px.
    let half = (min_spacing(&corners, cols) / 2.0 - 1.0).clamp(2.0, 11.0) as i32;
    refine_corners(&mat, &mut corners, half)?;
    // A ChArUco board passes for a chessboard, with corners pulled by the markers (0.9 px RMS
    // on the simulator's): a wrong calibration unless refused.
    if white_squares_hold_markers(image, &corners.to_vec(), cols as usize) {
        return Err(DetectionError::MarkersOnChessboard { cols, rows });
    }
    Ok(Some(corners))
}

/// Refine `corners` in `mat` to 1e-3 px (50 iterations at most) in windows of `half` pixels
/// either side.
pub(super) fn refine_corners(
    mat: &impl ToInputArray,
    corners: &mut Vector<Point2f>,
    half: i32,
) -> Result<(), DetectionError> {
    let criteria = TermCriteria::new(
        TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32,
        50,
        1e-3,
    )
    .map_err(cv("TermCriteria"))?;
    opencv::imgproc::corner_sub_pix(
        mat,
        corners,
        Size::new(half, half),
        Size::new(-1, -1),
        criteria,
    )
    .map_err(cv("cornerSubPix"))
}

/// Whether the lighter squares of the board are not uniformly light at their centres, as a
/// ChArUco board's are not: their centres' interquartile range is over 0.3 of the difference
/// between the two colours' medians.
fn white_squares_hold_markers(image: &GrayImage, corners: &[Point2f], cols: usize) -> bool {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let data = image.as_slice();
    let sample = |x: f32, y: f32| -> Option<f64> {
        let (cx, cy) = (x.round() as isize, y.round() as isize);
        if cx < 1 || cy < 1 || cx as usize + 1 >= w || cy as usize + 1 >= h {
            return None;
        }
        let px = |dx: isize, dy: isize| data.get((cy + dy) as usize * w + (cx + dx) as usize);
        let sum: f64 = (-1..=1)
            .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
            .filter_map(|(dx, dy)| px(dx, dy))
            .map(|&v| f64::from(v))
            .sum();
        Some(sum / 9.0)
    };
    let rows = corners.len() / cols.max(1);
    let mut classes: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for j in 0..rows.saturating_sub(1) {
        for i in 0..cols.saturating_sub(1) {
            let at = |i: usize, j: usize| corners.get(j * cols + i).copied();
            let (Some(a), Some(b), Some(c), Some(d)) =
                (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1))
            else {
                continue;
            };
            let (x, y) = ((a.x + b.x + c.x + d.x) / 4.0, (a.y + b.y + c.y + d.y) / 4.0);
            if let Some(v) = sample(x, y) {
                classes[(i + j) % 2].push(v);
            }
        }
    }
    let (m0, m1) = (crate::stats::median(&classes[0]), crate::stats::median(&classes[1]));
    let (light, separation) =
        if m0 > m1 { (&mut classes[0], m0 - m1) } else { (&mut classes[1], m1 - m0) };
    if light.len() < 4 {
        return false;
    }
    light.sort_by(f64::total_cmp);
    let quartile = |q: usize| light[(light.len() - 1) * q / 4];
    // A chessboard's light squares differ by lighting only; a ChArUco board's centres are
    // marker bits, light or dark (measured: interquartile range 0.6 of the separation).
    quartile(3) - quartile(1) > 0.3 * separation
}

/// The smallest distance between neighbouring corners along a row, pixels.
fn min_spacing(corners: &Vector<Point2f>, cols: u32) -> f32 {
    let pts: Vec<Point2f> = corners.to_vec();
    pts.windows(2)
        .enumerate()
        .filter(|(i, _)| (i + 1) % cols as usize != 0)
        .filter_map(|(_, w)| match w {
            [a, b] => Some((a.x - b.x).hypot(a.y - b.y)),
            _ => None,
        })
        .fold(f32::INFINITY, f32::min)
}
