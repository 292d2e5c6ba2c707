use super::*;
use proptest::prelude::*;

const EPS: f64 = 1e-12;

fn mass(singletons: &[f64], theta: f64) -> MassFunction {
    MassFunction::new(singletons.to_vec(), theta).unwrap()
}

fn certain(n: usize, on: usize) -> MassFunction {
    let mut p = vec![0.0; n];
    p[on] = 1.0;
    MassFunction::from_probabilities(&p, 0.0).unwrap()
}

fn assert_close(actual: f64, expected: f64, tol: f64) {
    assert!((actual - expected).abs() <= tol, "{actual} != {expected} (tolerance {tol})");
}

fn assert_valid(m: &MassFunction) {
    assert!(m.theta() >= 0.0 && m.singletons().iter().all(|&x| x >= 0.0), "{m:?}");
    let sum = m.singletons().iter().sum::<f64>() + m.theta();
    assert_close(sum, 1.0, 1e-12);
}

/// The paper's equation (6), N = 2, A = c1, B = c2, sensor 1 = TrICP, sensor 2 = SIFT:
///
/// m_icp  = {c1: 0.5, c2: 0.3, Θ: U1 = 0.2},  m_sift = {c1: 0.2, c2: 0.4, Θ: U2 = 0.4}.
///
/// K = P1(A)P2(B) + P1(B)P2(A) = 0.5·0.4 + 0.3·0.2 = 0.20 + 0.06 = 0.26, k = 1 − K = 0.74.
/// P(A) = (0.5·0.2 + 0.5·0.4 + 0.2·0.2) / 0.74 = (0.10 + 0.20 + 0.04) / 0.74 = 0.34/0.74 = 17/37
/// P(B) = (0.3·0.4 + 0.3·0.4 + 0.2·0.4) / 0.74 = (0.12 + 0.12 + 0.08) / 0.74 = 0.32/0.74 = 16/37
/// m(Θ) = U1·U2 / k = 0.08/0.74 = 4/37 (the paper leaves this term implicit); 17 + 16 + 4 = 37.
#[test]
fn equation_6_two_candidates() {
    let icp = mass(&[0.5, 0.3], 0.2);
    let sift = mass(&[0.2, 0.4], 0.4);
    let c = combine(&icp, &sift).unwrap();
    assert_close(c.conflict, 0.26, EPS);
    assert_close(c.mass.singletons()[0], 17.0 / 37.0, EPS);
    assert_close(c.mass.singletons()[1], 16.0 / 37.0, EPS);
    assert_close(c.mass.theta(), 4.0 / 37.0, EPS);
    assert_eq!(c.mass.best().map(|(i, _)| i), Some(0));
    // The paper's form, literally.
    let (p1a, p1b, u1, p2a, p2b, u2) = (0.5, 0.3, 0.2, 0.2, 0.4, 0.4);
    let k = 1.0 - p1a * p2b - p1b * p2a;
    assert_close(c.mass.singletons()[0], (p1a * p2a + p1a * u2 + u1 * p2a) / k, EPS);
    assert_close(c.mass.singletons()[1], (p1b * p2b + p1b * u2 + u1 * p2b) / k, EPS);
}

#[test]
fn from_probabilities_scales_by_one_minus_u() {
    let m = MassFunction::from_probabilities(&[2.0, 6.0, 0.0, 2.0], 0.3).unwrap();
    assert_eq!(m.theta(), 0.3);
    for (got, want) in m.singletons().iter().zip([0.14, 0.42, 0.0, 0.14]) {
        assert_close(*got, want, EPS);
    }
    // Huge probabilities do not overflow Σp.
    let m = MassFunction::from_probabilities(&[f64::MAX, f64::MAX], 0.0).unwrap();
    assert_eq!(m.singletons(), &[0.5, 0.5]);
    // U = 1 with no probability is the vacuous function.
    assert_eq!(MassFunction::from_probabilities(&[0.0; 3], 1.0), Ok(MassFunction::vacuous(3)));
}

#[test]
fn accessors_belief_plausibility_pignistic() {
    let m = mass(&[0.1, 0.4, 0.4, 0.0], 0.1);
    assert_eq!((m.len(), m.is_empty()), (4, false));
    assert_eq!(m.best().map(|(i, _)| i), Some(1), "first on ties");
    assert_close(m.best().unwrap().1, 0.4, EPS);
    assert_close(m.belief(&[0, 1]), 0.5, EPS);
    assert_close(m.plausibility(&[0, 1]), 0.6, EPS);
    assert_close(m.belief(&[1, 1, 7]), 0.4, EPS);
    assert_eq!((m.belief(&[]), m.plausibility(&[])), (0.0, 0.0));
    assert_close(m.belief(&[3, 2, 1, 0]), 1.0, EPS);
    assert_close(m.plausibility(&[3, 2, 1, 0]), 1.0, EPS);
    let bet = m.pignistic();
    for (got, want) in bet.iter().zip([0.125, 0.425, 0.425, 0.025]) {
        assert_close(*got, want, EPS);
    }
    let v = MassFunction::vacuous(5);
    assert_eq!((v.best(), v.theta(), v.singletons()), (None, 1.0, &[0.0; 5][..]));
    assert_eq!(v.pignistic(), vec![0.2; 5]);
    let empty = MassFunction::vacuous(0);
    assert!(empty.is_empty() && empty.best().is_none() && empty.pignistic().is_empty());
}

#[test]
fn new_renormalises_within_tolerance() {
    let m = mass(&[0.5, 0.5], 1e-10);
    assert_valid(&m);
    assert!(MassFunction::new(vec![], 1.0).is_ok());
}

#[test]
fn mass_errors() {
    use MassError::*;
    let nan = MassFunction::new(vec![0.5, f64::NAN], 0.5);
    assert!(matches!(nan, Err(NotFinite { index: Some(1), value }) if value.is_nan()));
    let inf = MassFunction::new(vec![0.5], f64::INFINITY);
    assert_eq!(inf, Err(NotFinite { index: None, value: f64::INFINITY }));
    let neg = MassFunction::new(vec![1.5, -0.5], 0.0);
    assert_eq!(neg, Err(Negative { index: Some(1), value: -0.5 }));
    assert_eq!(MassFunction::new(vec![0.5], -0.0), Err(DoesNotSumToOne { sum: 0.5 }));
    let over = MassFunction::new(vec![0.5, 0.4], 0.2);
    assert!(matches!(over, Err(DoesNotSumToOne { sum }) if (sum - 1.1).abs() < EPS));
    assert_eq!(MassFunction::new(vec![], 0.5), Err(DoesNotSumToOne { sum: 0.5 }));
    let fp = MassFunction::from_probabilities;
    assert_eq!(fp(&[1.0], 1.5), Err(UncertaintyOutOfRange { value: 1.5 }));
    assert_eq!(fp(&[1.0], -0.1), Err(UncertaintyOutOfRange { value: -0.1 }));
    assert!(matches!(fp(&[1.0], f64::NAN), Err(UncertaintyOutOfRange { .. })));
    assert!(matches!(fp(&[f64::NAN, 1.0], 0.5), Err(NotFinite { index: Some(0), .. })));
    assert_eq!(fp(&[1.0, -1.0], 0.5), Err(Negative { index: Some(1), value: -1.0 }));
    assert_eq!(fp(&[0.0, 0.0], 0.5), Err(NoProbability));
    assert_eq!(fp(&[], 0.5), Err(NoProbability), "empty frame");
    assert_eq!(fp(&[], 1.0), Ok(MassFunction::vacuous(0)));
}

#[test]
fn combine_errors() {
    let a = mass(&[0.5, 0.5], 0.0);
    let b = mass(&[0.2, 0.3, 0.1], 0.4);
    assert_eq!(combine(&a, &b), Err(CombineError::FrameMismatch { left: 2, right: 3 }));
    assert_eq!(combine_all(&[]), Err(CombineError::NoSources));
    let mismatch = combine_all(&[a.clone(), a.clone(), b]);
    assert_eq!(mismatch, Err(CombineError::FrameMismatch { left: 2, right: 3 }));
    let total = combine(&certain(3, 0), &certain(3, 2));
    assert_eq!(total, Err(CombineError::TotalConflict { conflict: 1.0 }));
    let total = combine_all(&[a, certain(2, 0), certain(2, 1)]);
    assert_eq!(total, Err(CombineError::TotalConflict { conflict: 1.0 }));
}

#[test]
fn near_total_conflict_is_still_accurate() {
    // Two confident sources that disagree: 1 − K = 2e-10·(1 − 1e-10), far below the rounding
    // error of 1 − (Σm1)(Σm2) + Σ m1m2, yet the result is an exact tie.
    let a = mass(&[1.0 - 1e-10, 1e-10], 0.0);
    let b = mass(&[1e-10, 1.0 - 1e-10], 0.0);
    let c = combine(&a, &b).unwrap();
    assert_close(c.mass.singletons()[0], 0.5, 1e-15);
    assert_close(c.mass.singletons()[1], 0.5, 1e-15);
    assert_close(c.conflict, 1.0 - 2e-10, 1e-15);
    // And the smallest conflicts keep their precision in the total.
    let d = mass(&[1.0 - 1e-20, 1e-20], 0.0);
    let all = combine_all(&[d.clone(), d.clone(), d]).unwrap();
    // Here 1 − 1e-20 rounds to 1: d = {1, 1e-20}, K1 = 2e-20, K2 = 1e-20 (+1e-40).
    assert_close(all.conflict / 3e-20, 1.0, 1e-9);
}

#[test]
fn combine_all_reports_total_conflict() {
    let a = mass(&[0.5, 0.3, 0.0], 0.2);
    let b = mass(&[0.1, 0.4, 0.3], 0.2);
    let c = mass(&[0.6, 0.0, 0.1], 0.3);
    let ab = combine(&a, &b).unwrap();
    let abc = combine(&ab.mass, &c).unwrap();
    let all = combine_all(&[a.clone(), b, c]).unwrap();
    assert_eq!(all.mass, abc.mass);
    assert_close(all.conflict, 1.0 - (1.0 - ab.conflict) * (1.0 - abc.conflict), EPS);
    assert_eq!(combine_all(std::slice::from_ref(&a)), Ok(Combination { mass: a, conflict: 0.0 }));
}

/// A random mass function over `n` candidates: sparse probabilities, U often 0 or 1.
fn arb_mass(n: usize) -> impl Strategy<Value = MassFunction> {
    let p = prop::collection::vec(prop_oneof![1 => Just(0.0), 4 => 0.0..1.0f64], n);
    let u = prop_oneof![1 => Just(0.0), 1 => Just(1.0), 6 => 0.0..=1.0f64];
    (p, u).prop_map(|(mut p, u)| {
        if p.iter().all(|&x| x == 0.0) {
            p[0] = 1.0;
        }
        MassFunction::from_probabilities(&p, u).unwrap()
    })
}

fn arb_pair() -> impl Strategy<Value = (MassFunction, MassFunction)> {
    (1..50usize).prop_flat_map(|n| (arb_mass(n), arb_mass(n)))
}

fn arb_triple() -> impl Strategy<Value = (MassFunction, MassFunction, MassFunction)> {
    (1..50usize).prop_flat_map(|n| (arb_mass(n), arb_mass(n), arb_mass(n)))
}

fn close_masses(x: &MassFunction, y: &MassFunction, tol: f64) -> bool {
    (x.theta() - y.theta()).abs() <= tol
        && x.singletons().iter().zip(y.singletons()).all(|(a, b)| (a - b).abs() <= tol)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn combination_is_a_mass_function((a, b) in arb_pair()) {
        assert_valid(&a);
        match combine(&a, &b) {
            Ok(c) => {
                assert_valid(&c.mass);
                prop_assert!((0.0..=1.0).contains(&c.conflict));
            }
            Err(CombineError::TotalConflict { conflict }) => prop_assert!(conflict > 1.0 - 1e-9),
            Err(e) => prop_assert!(false, "{e}"),
        }
    }

    #[test]
    fn commutative((a, b) in arb_pair()) {
        // Bitwise: the rule is written symmetrically.
        prop_assert_eq!(combine(&a, &b), combine(&b, &a));
    }

    #[test]
    fn associative((a, b, c) in arb_triple()) {
        let left = combine(&a, &b).and_then(|ab| combine(&ab.mass, &c));
        let right = combine(&b, &c).and_then(|bc| combine(&a, &bc.mass));
        match (left, right) {
            (Ok(l), Ok(r)) => prop_assert!(close_masses(&l.mass, &r.mass, 1e-9), "{l:?} {r:?}"),
            (Err(CombineError::TotalConflict { .. }), Err(CombineError::TotalConflict { .. })) => {}
            // Only at the threshold may one order fail and the other not.
            (l, r) => {
                let order = [a.clone(), b.clone(), c.clone()];
                let total = combine_all(&order).map_or_else(
                    |e| match e { CombineError::TotalConflict { conflict } => conflict, _ => 0.0 },
                    |all| all.conflict,
                );
                prop_assert!(total > 1.0 - 1e-9, "{l:?} {r:?}");
            }
        }
        // The total conflict does not depend on the order either.
        let abc = combine_all(&[a.clone(), b.clone(), c.clone()]);
        let cba = combine_all(&[c, b, a]);
        if let (Ok(x), Ok(y)) = (abc, cba) {
            prop_assert!((x.conflict - y.conflict).abs() <= 1e-9);
            prop_assert!(close_masses(&x.mass, &y.mass, 1e-9));
        }
    }

    #[test]
    fn vacuous_source_changes_nothing((a, _) in arb_pair()) {
        let v = MassFunction::vacuous(a.len());
        let c = combine(&a, &v).unwrap();
        prop_assert_eq!(c.conflict, 0.0);
        prop_assert!(close_masses(&c.mass, &a, 1e-14), "{:?} {:?}", c.mass, a);
        let c = combine(&v, &a).unwrap();
        prop_assert_eq!(c.conflict, 0.0);
        prop_assert!(close_masses(&c.mass, &a, 1e-14));
    }

    #[test]
    fn certain_source_decides((a, _) in arb_pair(), pick in any::<prop::sample::Index>()) {
        let on = pick.index(a.len());
        let sure = certain(a.len(), on);
        match combine(&a, &sure) {
            Ok(c) => {
                prop_assert!(close_masses(&c.mass, &sure, 1e-14));
                prop_assert_eq!(c.mass.best().map(|(i, _)| i), Some(on));
            }
            Err(CombineError::TotalConflict { conflict }) => {
                prop_assert!(a.singletons()[on] + a.theta() < 1e-12);
                prop_assert!(!conflict.is_nan() && conflict > 1.0 - 1e-9);
            }
            Err(e) => prop_assert!(false, "{e}"),
        }
    }

    #[test]
    fn certain_sources_on_different_candidates_conflict_totally(
        n in 2..50usize,
        i in any::<prop::sample::Index>(),
        j in any::<prop::sample::Index>(),
    ) {
        let (i, j) = (i.index(n), j.index(n));
        prop_assume!(i != j);
        let r = combine(&certain(n, i), &certain(n, j));
        prop_assert_eq!(r, Err(CombineError::TotalConflict { conflict: 1.0 }));
    }

    #[test]
    fn from_probabilities_puts_exactly_u_on_theta(
        p in prop::collection::vec(0.0..1e6f64, 1..50),
        u in 0.0..=1.0f64,
    ) {
        prop_assume!(p.iter().any(|&x| x > 0.0));
        let m = MassFunction::from_probabilities(&p, u).unwrap();
        prop_assert_eq!(m.theta(), u);
        assert_valid(&m);
        let sum: f64 = p.iter().sum();
        for (got, x) in m.singletons().iter().zip(&p) {
            prop_assert!((got - (1.0 - u) * x / sum).abs() <= 1e-12);
        }
        let bet: f64 = m.pignistic().iter().sum();
        prop_assert!((bet - 1.0).abs() <= 1e-12);
    }
}
