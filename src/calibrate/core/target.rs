//! The calibration target: a chessboard, or a ChArUco board (a chessboard with an ArUco marker
//! in each white square). The markers name every corner, so a ChArUco board seen only in part
//! still gives a view, and its orientation is never ambiguous.
//!
//! Corners are numbered as OpenCV numbers ChArUco corners: corner `(i, j)` (i along a row) is
//! `j · cols + i`, at `(i · square, j · square, 0)` on the board, the first inner corner the
//! origin.

use super::charuco;
use super::chessboard::find_corners;
use super::error::DetectionError;
use dsloc_hal::GrayImage;
use opencv::core::{Point2f, Point3f, Vector};

/// The pattern on the board.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pattern {
    /// Plain black and white squares; the whole board must be in view.
    Chessboard,
    /// ArUco markers of `dictionary` centred in the white squares, `marker_mm` a side, as
    /// OpenCV's `CharucoBoard` lays them out (top-left square black, ids row by row).
    Charuco {
        /// Side of a marker, mm.
        marker_mm: f64,
        /// The marker dictionary.
        dictionary: charuco::Dictionary,
    },
}

/// A board: its inner corners, square size and pattern.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Target {
    /// Inner corners along a row (ChArUco: squares across minus one).
    pub cols: u32,
    /// Inner corners along a column.
    pub rows: u32,
    /// Side of a square, mm.
    pub square_mm: f64,
    /// Chessboard or ChArUco.
    pub pattern: Pattern,
}

impl Target {
    /// A plain `cols × rows` chessboard of `square_mm` squares.
    pub fn chessboard(cols: u32, rows: u32, square_mm: f64) -> Self {
        Target { cols, rows, square_mm, pattern: Pattern::Chessboard }
    }

    /// Fewest corners a view must show to count: the whole board for a chessboard; for
    /// ChArUco, six corners over at least two rows and two columns.
    pub fn min_corners(&self) -> usize {
        match self.pattern {
            Pattern::Chessboard => (self.cols * self.rows) as usize,
            Pattern::Charuco { .. } => 6,
        }
    }

    /// The board position of corner `id`.
    pub fn corner_point(&self, id: u32) -> Point3f {
        let s = self.square_mm as f32;
        let cols = self.cols.max(1);
        Point3f::new((id % cols) as f32 * s, (id / cols) as f32 * s, 0.0)
    }

    /// For a ChArUco board, the first problem with its markers as `(key, reason)`: markers
    /// must fit in their squares, and the dictionary must have one for each white square.
    pub fn charuco_problem(&self) -> Option<(&'static str, String)> {
        let Pattern::Charuco { marker_mm, dictionary } = self.pattern else { return None };
        if self.cols < 2 || self.rows < 2 {
            return Some((
                "board",
                format!("{}x{}: at least 2 inner corners each way", self.cols, self.rows),
            ));
        }
        if !(marker_mm.is_finite() && marker_mm > 0.0 && marker_mm < self.square_mm) {
            let s = self.square_mm;
            return Some((
                "charuco",
                format!("marker side {marker_mm} mm must be within 0..{s} mm (the square)"),
            ));
        }
        let markers = ((self.cols + 1) * (self.rows + 1) / 2) as usize;
        if markers > dictionary.len() {
            let name = dictionary.name();
            return Some((
                "dictionary",
                format!(
                    "{name} has {} markers; a {}x{} ChArUco board needs {markers}",
                    dictionary.len(),
                    self.cols,
                    self.rows
                ),
            ));
        }
        None
    }

    /// What the board is called in messages, e.g. "9×6 chessboard".
    pub fn describe(&self) -> String {
        match self.pattern {
            Pattern::Chessboard => format!("{}×{} chessboard", self.cols, self.rows),
            Pattern::Charuco { dictionary, .. } => {
                format!("{}×{} ChArUco board ({})", self.cols, self.rows, dictionary.name())
            }
        }
    }
}

/// The corners found in one image: their ids and sub-pixel image positions, in step.
#[derive(Debug, Clone, Default)]
pub struct Detection {
    /// Corner ids (see the module documentation).
    pub ids: Vec<u32>,
    /// Image positions, px.
    pub points: Vector<Point2f>,
}

impl Detection {
    /// The board positions of the detected corners, in step with `points`.
    pub fn object_points(&self, target: &Target) -> Vector<Point3f> {
        self.ids.iter().map(|&id| target.corner_point(id)).collect()
    }

    /// The corners of `self` whose ids `other` also has: (ids, own points, other's points).
    pub fn common(&self, other: &Detection) -> (Vec<u32>, Vector<Point2f>, Vector<Point2f>) {
        let (mut ids, mut a, mut b) = (Vec::new(), Vector::new(), Vector::new());
        for (k, id) in self.ids.iter().enumerate() {
            let Some(m) = other.ids.iter().position(|o| o == id) else { continue };
            if let (Ok(p), Ok(q)) = (self.points.get(k), other.points.get(m)) {
                ids.push(*id);
                a.push(p);
                b.push(q);
            }
        }
        (ids, a, b)
    }

    /// Whether the corners are enough for `target` and not all on one row or column (a
    /// calibration needs corners off one line).
    pub fn usable(&self, target: &Target) -> bool {
        usable_ids(&self.ids, target)
    }
}

/// Whether corner ids `ids` are enough for `target` and spread over two rows and two columns.
pub fn usable_ids(ids: &[u32], target: &Target) -> bool {
    let cols = target.cols.max(1);
    let Some(&first) = ids.first() else { return false };
    let spread = |f: &dyn Fn(u32) -> u32| ids.iter().any(|&id| f(id) != f(first));
    ids.len() >= target.min_corners() && spread(&|id| id % cols) && spread(&|id| id / cols)
}

/// The corners of `target` in `image`; `None` when too few are found.
pub fn detect(image: &GrayImage, target: &Target) -> Result<Option<Detection>, DetectionError> {
    let found = match target.pattern {
        Pattern::Chessboard => find_corners(image, target.cols, target.rows)?
            .map(|points| Detection { ids: (0..points.len() as u32).collect(), points }),
        Pattern::Charuco { marker_mm, dictionary } => {
            charuco::find_charuco_corners(image, target, marker_mm, dictionary)?
        }
    };
    Ok(found.filter(|d| d.usable(target)))
}

#[cfg(test)]
mod tests {
    use super::*;
    use opencv::prelude::*;

    #[test]
    fn ids_number_corners_row_by_row() {
        let t = Target::chessboard(9, 6, 10.0);
        assert_eq!(t.corner_point(0), Point3f::new(0.0, 0.0, 0.0));
        assert_eq!(t.corner_point(10), Point3f::new(10.0, 10.0, 0.0));
        assert_eq!(t.corner_point(53), Point3f::new(80.0, 50.0, 0.0));
    }

    #[test]
    fn corners_on_one_line_are_not_usable() {
        let t = Target {
            pattern: Pattern::Charuco {
                marker_mm: 7.0,
                dictionary: charuco::Dictionary::DICT_4X4_50,
            },
            ..Target::chessboard(9, 6, 10.0)
        };
        assert!(!usable_ids(&[0, 1, 2, 3, 4, 5, 6], &t), "one row");
        assert!(!usable_ids(&[0, 9, 18, 27, 36, 45], &t), "one column");
        assert!(!usable_ids(&[0, 1, 9, 10, 11], &t), "five corners");
        assert!(usable_ids(&[0, 1, 2, 9, 10, 11], &t));
        assert!(!usable_ids(&[], &Target { cols: 0, rows: 0, ..t }), "no corners, no board");
    }

    #[test]
    fn common_corners_keep_both_images_in_step() {
        let d = |ids: &[u32]| Detection {
            ids: ids.to_vec(),
            points: ids.iter().map(|&i| Point2f::new(i as f32, 0.0)).collect(),
        };
        let (ids, a, b) = d(&[3, 5, 7, 9]).common(&d(&[9, 4, 5]));
        assert_eq!(ids, [5, 9]);
        assert_eq!(a.to_vec(), b.to_vec());
    }
}
