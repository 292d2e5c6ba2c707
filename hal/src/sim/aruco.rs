//! The ArUco markers of a ChArUco board, as OpenCV's `aruco::CharucoBoard::draw` lays them
//! out: one marker centred in each white square, ids counted row by row from the top-left
//! square over the white squares only, each marker a black border cell around 4 × 4 bit cells
//! (bit 1 white). Only the dictionary `DICT_4X4_50` is drawn; a test in the dsloc crate checks
//! this table against OpenCV's.

/// `DICT_4X4_50`: marker id → its 16 bits, row by row, most significant bit first.
pub const DICT_4X4_50: [u16; 50] = [
    0xb532, 0x0f9a, 0x332d, 0x9946, 0x549e, 0x79cd, 0x9e2e, 0xc4f2, 0xfeda, 0xcf56, 0xf991, 0x11a7,
    0x0eb7, 0x2a0f, 0x24b1, 0x263e, 0x4665, 0x6600, 0x6c5e, 0x76af, 0x868b, 0xb02b, 0xccd5, 0xdd82,
    0xfe47, 0x9471, 0xace4, 0xa554, 0x2123, 0x346f, 0x4415, 0x57b2, 0x9ecf, 0xf0cb, 0x08ae, 0x0929,
    0x1875, 0x04ff, 0x0df6, 0x1c5a, 0x1718, 0x2a28, 0x328c, 0x38b2, 0x24e8, 0x2eeb, 0x2d3f, 0x4b64,
    0x502e, 0x5013,
];

/// Cells along a marker's side: the 4 bits and a border cell either side.
pub const MARKER_CELLS: u32 = 6;

/// Whether cell `(col, row)` (0..6 each, from the marker's top-left) of marker `id` is dark.
pub fn marker_cell_dark(id: usize, col: u32, row: u32) -> bool {
    let inner = |c: u32| (1..=4).contains(&c);
    if !(inner(col) && inner(row)) {
        return true;
    }
    let Some(&code) = DICT_4X4_50.get(id) else { return true };
    let bit = 15 - ((row - 1) * 4 + (col - 1));
    code >> bit & 1 == 0
}

/// The id of the marker in square `(x, y)` of a board `squares_x` squares wide whose top-left
/// square is black; `None` for black squares.
pub fn marker_id(x: u32, y: u32, squares_x: u32) -> Option<usize> {
    if x % 2 == y % 2 {
        return None;
    }
    // White squares before row y: half of each earlier row, rounded by the row's parity.
    let before: u32 = (0..y).map(|r| (squares_x + r % 2) / 2).sum();
    // In row y, the white squares left of x.
    let in_row = if y.is_multiple_of(2) { x / 2 } else { x.div_ceil(2) };
    Some((before + in_row) as usize)
}

/// How many markers a board of `squares_x × squares_y` squares carries.
pub fn marker_count(squares_x: u32, squares_y: u32) -> usize {
    (squares_x as usize * squares_y as usize) / 2
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_squares_are_numbered_row_by_row() {
        // 5 × 4 squares (OpenCV's drawing of CharucoBoard::create(5, 4, ...)): row 0 has white
        // squares at x = 1, 3; row 1 at x = 0, 2, 4.
        assert_eq!(marker_id(0, 0, 5), None);
        assert_eq!(marker_id(1, 0, 5), Some(0));
        assert_eq!(marker_id(3, 0, 5), Some(1));
        assert_eq!(marker_id(0, 1, 5), Some(2));
        assert_eq!(marker_id(4, 1, 5), Some(4));
        assert_eq!(marker_id(1, 2, 5), Some(5));
        assert_eq!(marker_id(4, 3, 5), Some(9));
        assert_eq!(marker_count(5, 4), 10);
        assert_eq!(marker_count(10, 7), 35);
    }

    #[test]
    fn marker_zero_starts_with_bits_1011() {
        // OpenCV draws marker 0's first bit row as white, black, white, white.
        let row: Vec<bool> = (1..=4).map(|c| marker_cell_dark(0, c, 1)).collect();
        assert_eq!(row, [false, true, false, false]);
        assert!(marker_cell_dark(0, 0, 3) && marker_cell_dark(0, 5, 5));
    }
}
