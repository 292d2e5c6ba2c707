//! Why a board could not be detected, or OpenCV's calibration calls on its corners failed: the
//! one error of the shared core, which every procedure's error wraps.

/// What went wrong in the detectors or the solver.
#[derive(Debug, thiserror::Error)]
pub enum DetectionError {
    /// A ChArUco board was looked for as a chessboard: it passes for one, with its corners
    /// pulled by the markers, so the calibration would be wrong.
    #[error(
        "--charuco: the {cols}x{rows} board's white squares hold markers: a ChArUco board; \
         pass --charuco MARKER_MM (and --dictionary)"
    )]
    MarkersOnChessboard {
        /// Inner corners along a row.
        cols: u32,
        /// Inner corners along a column.
        rows: u32,
    },
    /// OpenCV failed in an operation.
    #[error("OpenCV {operation}: {message}")]
    OpenCv {
        /// The OpenCV function.
        operation: &'static str,
        /// OpenCV's message.
        message: String,
    },
}

/// A mapper from an OpenCV error to [`DetectionError::OpenCv`] for `operation`.
pub(crate) fn cv(operation: &'static str) -> impl Fn(opencv::Error) -> DetectionError {
    move |e| DetectionError::OpenCv { operation, message: e.message }
}
