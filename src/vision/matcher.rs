//! Descriptor matching over gated candidate pairs: Lowe's ratio test and mutual consistency.

use super::Descriptor;

/// Squared L2 distance between two descriptors.
pub(crate) fn distance2(a: &Descriptor, b: &Descriptor) -> f32 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

#[derive(Debug, Clone, Copy)]
struct Best {
    index: usize,
    d2: f32,
    second_d2: f32,
}

impl Best {
    const NONE: Best = Best { index: usize::MAX, d2: f32::INFINITY, second_d2: f32::INFINITY };

    fn offer(&mut self, index: usize, d2: f32) {
        if d2 < self.d2 {
            self.second_d2 = self.d2;
            *self = Best { index, d2, ..*self };
        } else if d2 < self.second_d2 {
            self.second_d2 = d2;
        }
    }
}

/// Matching thresholds.
#[derive(Debug, Clone, Copy)]
pub(crate) struct MatchRule {
    /// Lowe's ratio: best distance < ratio × second best (both sides).
    pub ratio: f32,
    /// Largest accepted distance (descriptor units, L2).
    pub max_distance: f32,
}

/// Matches `(query, train, distance)` among `candidates` (pairs allowed by the geometry): each
/// the best of the other's candidates both ways, and passing the ratio test both ways.
/// A feature with a single candidate passes the ratio test trivially.
pub(crate) fn mutual_matches(
    queries: &[Descriptor],
    trains: &[Descriptor],
    candidates: &[(usize, usize)],
    rule: MatchRule,
) -> Vec<(usize, usize, f32)> {
    let mut best_q = vec![Best::NONE; queries.len()];
    let mut best_t = vec![Best::NONE; trains.len()];
    for &(q, t) in candidates {
        let (Some(a), Some(b)) = (queries.get(q), trains.get(t)) else { continue };
        let d2 = distance2(a, b);
        if let (Some(bq), Some(bt)) = (best_q.get_mut(q), best_t.get_mut(t)) {
            bq.offer(t, d2);
            bt.offer(q, d2);
        }
    }
    let ratio2 = rule.ratio * rule.ratio;
    let max2 = rule.max_distance * rule.max_distance;
    let passes = |b: &Best| b.d2 <= max2 && b.d2 < ratio2 * b.second_d2;
    let mut out = Vec::new();
    for (q, bq) in best_q.iter().enumerate() {
        let Some(bt) = best_t.get(bq.index) else { continue };
        if bt.index == q && passes(bq) && passes(bt) {
            out.push((q, bq.index, bq.d2.sqrt()));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn desc(seed: u32) -> Descriptor {
        let mut d = [0.0f32; 128];
        for (i, v) in d.iter_mut().enumerate() {
            *v = ((seed as usize * 31 + i * 17) % 97) as f32;
        }
        d
    }

    const RULE: MatchRule = MatchRule { ratio: 0.8, max_distance: 1e6 };

    #[test]
    fn the_same_descriptor_matches_and_ambiguity_does_not() {
        // Query 0 lies halfway between trains 0 and 1.
        let mut between = desc(1);
        between[0] += 0.5;
        let q = vec![between, desc(2)];
        let mut near = desc(1);
        near[0] += 1.0;
        let t = vec![desc(1), near, desc(2)];
        let all: Vec<(usize, usize)> = (0..2).flat_map(|a| (0..3).map(move |b| (a, b))).collect();
        let m = mutual_matches(&q, &t, &all, RULE);
        // Query 0 has two equally good candidates: no match; query 1 is unique.
        assert_eq!(m.iter().map(|&(a, b, _)| (a, b)).collect::<Vec<_>>(), vec![(1, 2)]);
    }

    #[test]
    fn matches_are_mutual() {
        // Two queries whose best is the same train: only the closer one keeps it.
        let mut a = desc(5);
        a[3] += 40.0;
        let q = vec![desc(5), a];
        let t = vec![desc(5)];
        let m = mutual_matches(&q, &t, &[(0, 0), (1, 0)], MatchRule { ratio: 1.0, ..RULE });
        assert_eq!(m.iter().map(|&(a, b, _)| (a, b)).collect::<Vec<_>>(), vec![(0, 0)]);
    }

    #[test]
    fn distance_cap_and_bad_indices() {
        let q = vec![desc(1)];
        let t = vec![desc(9)];
        let far = MatchRule { ratio: 0.8, max_distance: 1.0 };
        assert!(mutual_matches(&q, &t, &[(0, 0)], far).is_empty());
        assert!(mutual_matches(&q, &t, &[(3, 0), (0, 7)], RULE).is_empty());
    }
}
