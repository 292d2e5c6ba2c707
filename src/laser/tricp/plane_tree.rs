//! A static 2-D k-d tree for the ICP's closest-point queries, started from hints.
//!
//! Between two ICP iterations a data point moves by little, so the model point it was paired
//! with last time is nearly always still nearest or close to it; so is the point its profile
//! neighbour was just paired with. The search starts at such a hint's leaf and climbs: each
//! level's other half is visited only if its box comes within the best distance so far, which
//! the hint keeps small. Each node keeps the tight box of its points, so a data point with no
//! model point within the correspondence gate (no overlap there) is turned away near the root.
//! kiddo's exact query can be neither started from a hint nor bounded without allocating its
//! answer; on the simulator's 500-point profiles this tree made TrICP 2.4 times as fast
//! (BENCHMARKS.md, "TrICP").

/// Largest number of points in a leaf.
const LEAF: usize = 8;

/// 2-D points in a k-d tree: median splits along the wider axis, leaves of up to 8 points.
#[derive(Debug, Clone)]
pub struct PlaneTree {
    /// The points, reordered so that each node's points are a contiguous range.
    points: Vec<[f64; 2]>,
    /// Their items (indices in the caller's order).
    items: Vec<u32>,
    /// Per item: its position in `points`, and its leaf.
    place: Vec<(u32, u32)>,
    /// Per node in heap order (root 1, children 2i and 2i + 1): the box `[min, max]` of its
    /// points, and their range in `points` (empty for unused slots).
    nodes: Vec<Node>,
}

#[derive(Debug, Clone, Copy, Default)]
struct Node {
    min: [f64; 2],
    max: [f64; 2],
    lo: u32,
    hi: u32,
}

impl PlaneTree {
    /// Build over `points`, whose indices are the items that queries return. Coordinates
    /// must be finite (NaN has no place in a k-d tree); at most `u32::MAX` points.
    pub fn new(points: &[[f64; 2]]) -> Self {
        let mut order: Vec<(u32, [f64; 2])> =
            points.iter().enumerate().map(|(i, p)| (i as u32, *p)).collect();
        let mut tree = PlaneTree {
            points: Vec::with_capacity(points.len()),
            items: Vec::with_capacity(points.len()),
            place: vec![(0, 0); points.len()],
            nodes: vec![Node::default(); node_slots(points.len())],
        };
        tree.build(&mut order, 0, 1);
        tree.points.extend(order.iter().map(|o| o.1));
        tree.items.extend(order.iter().map(|o| o.0));
        for (pos, &item) in tree.items.iter().enumerate() {
            tree.place[item as usize].0 = pos as u32;
        }
        tree
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the tree holds no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The point nearest to `q` among those within squared distance `max_d2` (inclusive;
    /// `f64::INFINITY` for all): (item, squared distance), or `None` when none is that close.
    /// `hints` are items likely to be near `q` (out-of-range ones are ignored): the search
    /// starts from the closest, which changes its time but not its answer (of equally near
    /// points, a hint is kept).
    #[inline]
    pub fn nearest(&self, q: &[f64; 2], max_d2: f64, hints: &[u32]) -> Option<(u32, f64)> {
        let mut best = (u32::MAX, max_d2.next_up());
        let mut start = None;
        for &h in hints {
            if let Some(&(pos, leaf)) = self.place.get(h as usize) {
                let d2 = dist2(&self.points[pos as usize], q);
                if d2 < best.1 {
                    best = (h, d2);
                    start = Some(leaf as usize);
                }
            }
        }
        match start {
            Some(leaf) => {
                let mut node = leaf;
                self.search(node, q, &mut best);
                while node > 1 {
                    let sibling = node ^ 1;
                    if self.box_dist2(sibling, q) < best.1 {
                        self.search(sibling, q, &mut best);
                    }
                    node /= 2;
                }
            }
            None if !self.is_empty() && self.box_dist2(1, q) < best.1 => {
                self.search(1, q, &mut best)
            }
            None => {}
        }
        (best.0 != u32::MAX).then_some(best)
    }

    /// Search the subtree at `node` for points strictly closer than `best`.
    fn search(&self, node: usize, q: &[f64; 2], best: &mut (u32, f64)) {
        let Node { lo, hi, .. } = self.nodes[node];
        let (lo, hi) = (lo as usize, hi as usize);
        if hi - lo <= LEAF {
            for k in lo..hi {
                let d2 = dist2(&self.points[k], q);
                if d2 < best.1 {
                    *best = (self.items[k], d2);
                }
            }
            return;
        }
        let (left, right) = (2 * node, 2 * node + 1);
        let (dl, dr) = (self.box_dist2(left, q), self.box_dist2(right, q));
        let (near, far, d_near, d_far) =
            if dl <= dr { (left, right, dl, dr) } else { (right, left, dr, dl) };
        if d_near < best.1 {
            self.search(near, q, best);
            if d_far < best.1 {
                self.search(far, q, best);
            }
        }
    }

    /// Squared distance from `q` to node `node`'s box (0 inside).
    #[inline]
    fn box_dist2(&self, node: usize, q: &[f64; 2]) -> f64 {
        let Node { min, max, .. } = self.nodes[node];
        let dz = (min[0] - q[0]).max(q[0] - max[0]).max(0.0);
        let dy = (min[1] - q[1]).max(q[1] - max[1]).max(0.0);
        dz * dz + dy * dy
    }

    /// Make `part` (positions `start..` in tree order) node `node`: its box and range, then,
    /// past a leaf's size, its halves at the median of the wider axis as nodes `2 node` and
    /// `2 node + 1`.
    fn build(&mut self, part: &mut [(u32, [f64; 2])], start: usize, node: usize) {
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for (_, p) in part.iter() {
            for a in 0..2 {
                min[a] = min[a].min(p[a]);
                max[a] = max[a].max(p[a]);
            }
        }
        let (lo, hi) = (start as u32, (start + part.len()) as u32);
        self.nodes[node] = Node { min, max, lo, hi };
        if part.len() <= LEAF {
            for (item, _) in part.iter() {
                self.place[*item as usize].1 = node as u32;
            }
            return;
        }
        let axis = usize::from(max[1] - min[1] > max[0] - min[0]);
        let mid = part.len() / 2;
        part.select_nth_unstable_by(mid, |a, b| a.1[axis].total_cmp(&b.1[axis]));
        let (left, right) = part.split_at_mut(mid);
        self.build(left, start, 2 * node);
        self.build(right, start + mid, 2 * node + 1);
    }
}

#[inline]
fn dist2(a: &[f64; 2], b: &[f64; 2]) -> f64 {
    let (dz, dy) = (a[0] - b[0], a[1] - b[1]);
    dz * dz + dy * dy
}

/// Heap slots needed for the nodes of a tree over `n` points.
fn node_slots(n: usize) -> usize {
    // Ranges halve (the larger half rounding up) at each level; `LEAF` or fewer is a leaf.
    let mut size = n.max(1);
    let mut slots = 2;
    while size > LEAF {
        size = size.div_ceil(2);
        slots *= 2;
    }
    slots
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used)]
mod tests {
    use super::*;
    use kiddo::{ImmutableKdTree, SquaredEuclidean};
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64;

    fn brute(points: &[[f64; 2]], q: &[f64; 2], max_d2: f64) -> Option<f64> {
        points.iter().map(|p| dist2(p, q)).filter(|&d| d <= max_d2).min_by(f64::total_cmp)
    }

    /// Point sets that stress a k-d tree: uniform, on a few lines (profiles), duplicates,
    /// all on one axis-parallel line.
    fn point_sets(rng: &mut Pcg64) -> Vec<Vec<[f64; 2]>> {
        let mut sets = Vec::new();
        for n in [1usize, 2, 7, 8, 9, 16, 17, 33, 100, 640] {
            sets.push(
                (0..n)
                    .map(|_| [rng.random_range(-2e3..2e3), rng.random_range(-2e3..2e3)])
                    .collect(),
            );
            sets.push(
                (0..n)
                    .map(|i| {
                        let t = i as f64 / n as f64;
                        let wall = (i * 3 / n.max(1)) as f64;
                        [1000.0 + 500.0 * wall + rng.random_range(-2.0..2.0), -800.0 + 1600.0 * t]
                    })
                    .collect(),
            );
            sets.push((0..n).map(|i| [(i % 3) as f64, 5.0]).collect());
        }
        sets
    }

    #[test]
    fn it_finds_what_a_brute_force_search_finds() {
        let mut rng = Pcg64::seed_from_u64(7);
        for points in point_sets(&mut rng) {
            let tree = PlaneTree::new(&points);
            assert_eq!(tree.len(), points.len());
            for _ in 0..300 {
                let q = [rng.random_range(-2.5e3..2.5e3), rng.random_range(-2.5e3..2.5e3)];
                let max_d2 =
                    if rng.random_bool(0.5) { f64::INFINITY } else { rng.random_range(0.0..4e5) };
                let hints: Vec<u32> = (0..rng.random_range(0..3))
                    .map(|_| rng.random_range(0..points.len() as u32 + 2))
                    .collect();
                let got = tree.nearest(&q, max_d2, &hints);
                let want = brute(&points, &q, max_d2);
                assert_eq!(
                    got.map(|g| g.1),
                    want,
                    "{} points, q {q:?}, hints {hints:?}",
                    points.len()
                );
                if let Some((item, d2)) = got {
                    assert_eq!(dist2(&points[item as usize], &q), d2);
                }
            }
        }
    }

    #[test]
    fn it_agrees_with_kiddo() {
        let mut rng = Pcg64::seed_from_u64(11);
        for points in point_sets(&mut rng) {
            let ours = PlaneTree::new(&points);
            let theirs: ImmutableKdTree<f64, 2> = ImmutableKdTree::new_from_slice(&points).unwrap();
            for _ in 0..200 {
                let q = [rng.random_range(-2.5e3..2.5e3), rng.random_range(-2.5e3..2.5e3)];
                let nn = theirs.query(&q).nearest_one::<SquaredEuclidean<f64>>().execute();
                let got = ours.nearest(&q, f64::INFINITY, &[]).unwrap();
                assert_eq!(got.1, nn.distance);
            }
        }
    }

    #[test]
    fn the_bound_is_inclusive_and_an_empty_tree_finds_nothing() {
        let tree = PlaneTree::new(&[[3.0, 4.0], [10.0, 0.0]]);
        assert_eq!(tree.nearest(&[0.0, 0.0], 25.0, &[]), Some((0, 25.0)));
        assert_eq!(tree.nearest(&[0.0, 0.0], 24.9, &[1]), None);
        assert_eq!(tree.nearest(&[0.0, 0.0], f64::INFINITY, &[1]), Some((0, 25.0)));
        let empty = PlaneTree::new(&[]);
        assert!(empty.is_empty());
        assert_eq!(empty.nearest(&[0.0, 0.0], f64::INFINITY, &[0]), None);
    }

    #[test]
    fn of_equally_near_points_the_hint_is_kept() {
        let tree = PlaneTree::new(&[[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]]);
        for h in 0..3 {
            assert_eq!(tree.nearest(&[0.0, 0.0], f64::INFINITY, &[h]), Some((h, 1.0)));
        }
    }
}
