//! Text in fixed-size fields: NUL-padded ASCII, so that any language reads it.

/// `s` as NUL-padded ASCII: other characters become `?`, and the text is cut to `N - 1` bytes
/// so that one NUL always ends it.
pub fn fixed<const N: usize>(s: &str) -> [u8; N] {
    let mut out = [0u8; N];
    let ascii = s.chars().map(|c| if c.is_ascii() && c != '\0' { c as u8 } else { b'?' });
    for (slot, b) in out.iter_mut().take(N.saturating_sub(1)).zip(ascii) {
        *slot = b;
    }
    out
}

/// The text of a NUL-padded field (up to its first NUL; empty when it is not UTF-8).
pub fn read(field: &[u8]) -> &str {
    let end = field.iter().position(|&b| b == 0).unwrap_or(field.len());
    std::str::from_utf8(field.get(..end).unwrap_or_default()).unwrap_or("")
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trip_cut_and_non_ascii() {
        let f: [u8; 8] = super::fixed("map");
        assert_eq!(super::read(&f), "map");
        let f: [u8; 4] = super::fixed("abcdef");
        assert_eq!(super::read(&f), "abc");
        let f: [u8; 8] = super::fixed("θ=1°");
        assert_eq!(super::read(&f), "?=1?");
    }
}
