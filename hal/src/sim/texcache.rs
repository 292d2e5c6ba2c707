//! Decoded blobs and the per-thread cache of per-cell blob lists used by
//! [`Texture`](super::texture::Texture).
//!
//! A point is covered only by blobs of the 2 × 2 cells around its nearest cell corner, i.e.
//! by the blobs of one "dual cell" (a cell-sized square centred on a corner). The list of the
//! blobs that can reach a dual cell is built once, filtered by their largest possible reach,
//! and kept until the cache fills up; a pixel then costs one lookup and a short list.

/// One decoded blob: centre, semi-axes, orientation and signed amplitude.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Blob {
    pub(crate) cs: f32,
    pub(crate) ch: f32,
    pub(crate) a: f32,
    pub(crate) inv_a: f32,
    pub(crate) inv_b: f32,
    pub(crate) cos: f32,
    pub(crate) sin: f32,
    pub(crate) amp: f32,
    /// Square of the largest reach, 1.5 `a` (at the softest edge).
    pub(crate) reach2_max: f32,
}

/// The summed blob values at `(s, h)` for a pixel covering `fp` mm.
#[inline]
pub(crate) fn sum_blobs(blobs: &[Blob], s: f32, h: f32, fp: f32) -> f32 {
    let mut v = 0.0;
    for b in blobs {
        let (ds, dh) = (s - b.cs, h - b.ch);
        let d2 = ds * ds + dh * dh;
        if d2 >= b.reach2_max {
            continue; // most blobs of a list: decided without the footprint
        }
        // Edge softness in units of the semi-axis: proportional to size, widened by the
        // pixel footprint; beyond half the blob is faded instead of blurred further.
        let mut w = 0.25 + fp * b.inv_a;
        let mut fade = 1.0;
        if w > 0.5 {
            fade = 0.5 / w;
            w = 0.5;
        }
        let reach = b.a * (1.0 + w);
        if d2 >= reach * reach {
            continue;
        }
        let x = (ds * b.cos + dh * b.sin) * b.inv_a;
        let y = (dh * b.cos - ds * b.sin) * b.inv_b;
        let r = (x * x + y * y).sqrt();
        let t = ((1.0 + w - r) / (2.0 * w)).clamp(0.0, 1.0);
        v += b.amp * t * t * (3.0 - 2.0 * t) * fade;
    }
    v
}

/// log2 of the number of hash slots; the cache is flushed when half of them are used.
const SLOT_BITS: u32 = 13;
/// Flush when the lists hold this many blobs (keeps the cache within the L2 cache).
const ARENA_MAX: usize = 1 << 15;

#[derive(Debug, Clone, Copy, Default)]
struct Slot {
    key: u64,
    i: i64,
    j: i64,
    start: u32,
    len: u32,
    used: bool,
}

/// Dual-cell blob lists built for recent pixels, so neighbouring pixels on one surface do not
/// redo the hashing; one per rendering thread. Purely a speed-up: results are identical
/// without it.
#[derive(Debug, Clone)]
pub struct TextureCache {
    slots: Vec<Slot>,
    used: usize,
    arena: Vec<Blob>,
    /// The last slot looked up: consecutive pixels mostly share a dual cell.
    last: Slot,
}

impl Default for TextureCache {
    fn default() -> Self {
        TextureCache {
            slots: vec![Slot::default(); 1 << SLOT_BITS],
            used: 0,
            arena: Vec::with_capacity(ARENA_MAX + 256),
            last: Slot::default(),
        }
    }
}

impl TextureCache {
    /// The list of dual cell `(i, j)` of texture `key`, built by `build` when missing.
    #[inline]
    pub(crate) fn list<B>(&mut self, key: u64, i: i64, j: i64, build: B) -> &[Blob]
    where
        B: FnOnce(&mut Vec<Blob>),
    {
        let l = self.last;
        if !(l.used && l.key == key && l.i == i && l.j == j) {
            self.last = self.find(key, i, j, build);
        }
        let (start, len) = (self.last.start as usize, self.last.len as usize);
        self.arena.get(start..start + len).unwrap_or(&[])
    }

    fn find<B>(&mut self, key: u64, i: i64, j: i64, build: B) -> Slot
    where
        B: FnOnce(&mut Vec<Blob>),
    {
        let mask = (1usize << SLOT_BITS) - 1;
        let hash = (key
            ^ (i as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (j as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f))
        .wrapping_mul(0x2545_f491_4f6c_dd1d);
        let mut k = (hash >> (64 - SLOT_BITS)) as usize;
        // Linear probing; the table is never more than half full, so an empty slot exists.
        while let Some(s) = self.slots.get(k) {
            if !s.used {
                break;
            }
            if s.key == key && s.i == i && s.j == j {
                return *s;
            }
            k = (k + 1) & mask;
        }
        if self.used >= (1 << (SLOT_BITS - 1)) || self.arena.len() >= ARENA_MAX {
            self.slots.iter_mut().for_each(|s| s.used = false);
            self.used = 0;
            self.arena.clear();
            k = (hash >> (64 - SLOT_BITS)) as usize;
        }
        let start = self.arena.len();
        build(&mut self.arena);
        let slot = Slot {
            key,
            i,
            j,
            start: start as u32,
            len: (self.arena.len() - start) as u32,
            used: true,
        };
        if let Some(s) = self.slots.get_mut(k) {
            *s = slot;
            self.used += 1;
        }
        slot
    }
}
