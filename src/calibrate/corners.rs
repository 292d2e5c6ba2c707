//! Chessboard corners at sub-pixel precision.

use super::error::{cv, StereoCalibError};
use dsloc_hal::GrayImage;
use opencv::core::{Point2f, Size, TermCriteria, TermCriteria_Type, Vector};
use opencv::prelude::*;

/// The inner corners of a `cols × rows` chessboard in `image`, row by row as OpenCV orders
/// them, refined to sub-pixel precision; `None` when the board is not found.
pub fn find_corners(
    image: &GrayImage,
    cols: u32,
    rows: u32,
) -> Result<Option<Vector<Point2f>>, StereoCalibError> {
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
    let criteria = TermCriteria::new(
        TermCriteria_Type::COUNT as i32 + TermCriteria_Type::EPS as i32,
        50,
        1e-3,
    )
    .map_err(cv("TermCriteria"))?;
    opencv::imgproc::corner_sub_pix(
        &mat,
        &mut corners,
        Size::new(half, half),
        Size::new(-1, -1),
        criteria,
    )
    .map_err(cv("cornerSubPix"))?;
    Ok(Some(corners))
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
