//! Byte edits of a valid input: flips, overwrites, insertions, deletions, cuts.

use proptest::prelude::*;
use proptest::sample::Index;

/// One edit of a byte string; positions are fractions of the length at the time of the edit.
#[derive(Debug, Clone)]
pub enum Edit {
    /// Flip one bit of a byte.
    Flip { at: Index, bit: u8 },
    /// Overwrite a byte.
    Set { at: Index, byte: u8 },
    /// Insert bytes before a position.
    Insert { at: Index, bytes: Vec<u8> },
    /// Remove up to `len` bytes from a position.
    Delete { at: Index, len: usize },
    /// Cut the input at a position.
    Truncate { at: Index },
}

/// Bytes worth inserting: structure characters of the text formats, a CR, invalid UTF-8,
/// and anything.
fn inserted_bytes() -> impl Strategy<Value = Vec<u8>> {
    prop_oneof![
        proptest::sample::select(
            [
                &b"\n"[..],
                b"\r\n",
                b"\r",
                b",",
                b":",
                b"=",
                b"[",
                b"]",
                b"{",
                b"}",
                b"\"",
                b"'",
                b"#",
                b"\t",
                b" ",
                b"-",
                b".",
                b"0",
                b"9",
                b"e",
                b"\xff",
                b"\xc3",
                b"\xe2\x82",
                b"\0",
                b"nan",
                b"inf",
                b"[[",
                b"\"\"\"",
                b"99999999999999999999"
            ]
            .to_vec()
        )
        .prop_map(<[u8]>::to_vec),
        proptest::collection::vec(any::<u8>(), 1..8),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        3 => (any::<Index>(), 0..8u8).prop_map(|(at, bit)| Edit::Flip { at, bit }),
        2 => (any::<Index>(), any::<u8>()).prop_map(|(at, byte)| Edit::Set { at, byte }),
        2 => (any::<Index>(), inserted_bytes()).prop_map(|(at, bytes)| Edit::Insert { at, bytes }),
        2 => (any::<Index>(), 1..16usize).prop_map(|(at, len)| Edit::Delete { at, len }),
        1 => any::<Index>().prop_map(|at| Edit::Truncate { at }),
    ]
}

/// One to `max` edits.
pub fn edits(max: usize) -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..=max)
}

/// `input` with `edits` applied in order, and the first byte offset an edit touched (every
/// byte before it is as in `input`).
pub fn apply(input: &[u8], edits: &[Edit]) -> (Vec<u8>, usize) {
    let mut out = input.to_vec();
    let mut first = input.len();
    for edit in edits {
        // A position in 0..len (0..=len for an insertion or a cut).
        let at = |i: &Index, len: usize| if len == 0 { 0 } else { i.index(len) };
        let touched = match edit {
            Edit::Flip { at: i, bit } if !out.is_empty() => {
                let k = at(i, out.len());
                out[k] ^= 1 << bit;
                k
            }
            Edit::Set { at: i, byte } if !out.is_empty() => {
                let k = at(i, out.len());
                out[k] = *byte;
                k
            }
            Edit::Insert { at: i, bytes } => {
                let k = at(i, out.len() + 1);
                out.splice(k..k, bytes.iter().copied());
                k
            }
            Edit::Delete { at: i, len } if !out.is_empty() => {
                let k = at(i, out.len());
                out.drain(k..(k + len).min(out.len()));
                k
            }
            Edit::Truncate { at: i } => {
                let k = at(i, out.len() + 1);
                out.truncate(k);
                k
            }
            _ => continue,
        };
        first = first.min(touched);
    }
    (out, first)
}

/// The 1-based line holding byte `offset` of `bytes` (the line count + 1 past the end of a
/// text ending in a newline).
pub fn line_at(bytes: &[u8], offset: usize) -> usize {
    bytes[..offset.min(bytes.len())].iter().filter(|&&b| b == b'\n').count() + 1
}
