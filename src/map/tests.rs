use super::picture::Figure;
use super::*;
use crate::laser::{Profile, ProfilePoint};
use crate::vision::{Descriptor, Landmark, StereoView};
use dsloc_hal::Pose2;
use nalgebra::Vector3;
use std::f64::consts::FRAC_PI_2;

fn profile(points: &[[f64; 2]]) -> Profile {
    let points = points
        .iter()
        .map(|&[z_mm, y_mm]| ProfilePoint { z_mm, y_mm, column: 0, row: 0.0, quality: 10.0 })
        .collect();
    Profile { points, ..Profile::default() }
}

/// A room: four walls 4 m × 3 m seen from the centre, a point every 5 mm.
fn room() -> Profile {
    let mut pts = Vec::new();
    for i in 0..=800 {
        let t = -2000.0 + 5.0 * f64::from(i);
        pts.extend([[t, 1500.0], [t, -1500.0]]);
    }
    for i in 0..=600 {
        let t = -1500.0 + 5.0 * f64::from(i);
        pts.extend([[2000.0, t], [-2000.0, t]]);
    }
    profile(&pts)
}

fn descriptor(seed: u32) -> Descriptor {
    let mut d = [0f32; 128];
    for (k, v) in d.iter_mut().enumerate() {
        *v = ((seed as usize * 37 + k * 11) % 97) as f32;
    }
    d
}

fn landmark(position_mm: Vector3<f64>, descriptor: Descriptor) -> Landmark {
    Landmark { left_px: [0.0; 2], right_px: [0.0; 2], position_mm, descriptor, size: 3.0 }
}

fn view(landmarks: Vec<Landmark>) -> StereoView {
    StereoView { landmarks, ..StereoView::default() }
}

/// Map points (z, y, up) as seen from `pose`: the robot-frame landmarks.
fn seen_from(pose: &Pose2, map_points: &[[f64; 3]]) -> StereoView {
    let inv = pose.inverse();
    view(
        map_points
            .iter()
            .enumerate()
            .map(|(i, &[z, y, up])| {
                let [f, l] = inv.transform_point([z, y]);
                landmark(Vector3::new(f, l, up), descriptor(i as u32))
            })
            .collect(),
    )
}

#[test]
fn a_point_ahead_of_a_robot_facing_left_lands_on_the_map_y_axis() {
    let mut map = LaserMap::with_cell(20.0);
    map.insert(&Pose2::new(0.0, 0.0, FRAC_PI_2), &profile(&[[1000.0, 0.0]]));
    let p = map.points().next().unwrap();
    assert!(p.z_mm.abs() < 1e-9 && (p.y_mm - 1000.0).abs() < 1e-9, "{p:?}");

    let mut features = FeatureMap::default();
    let lm = landmark(Vector3::new(1000.0, 0.0, 300.0), descriptor(1));
    features.insert(&Pose2::new(0.0, 0.0, FRAC_PI_2), &view(vec![lm]));
    let f = features.features().next().unwrap();
    assert!((f.position_mm - Vector3::new(0.0, 1000.0, 300.0)).norm() < 1e-9, "{f:?}");
}

#[test]
fn the_laser_map_stays_bounded_however_often_the_room_is_seen() {
    let mut map = LaserMap::with_cell(20.0);
    let room = room();
    map.insert(&Pose2::default(), &room);
    let cells = map.len();
    assert!((600..=800).contains(&cells), "{cells} cells for a 14 m perimeter at 20 mm");
    for _ in 0..1000 {
        map.insert(&Pose2::default(), &room);
    }
    assert_eq!(map.len(), cells);
    for k in 0..1000 {
        // From slightly different poses: still the same cells, by and large.
        map.insert(&Pose2::new(f64::from(k % 3), 0.0, 0.0), &room);
    }
    assert!(map.len() <= cells + cells / 10, "{} cells after 2001 insertions", map.len());
    let total: u64 = map.points().map(|p| p.count).sum();
    assert_eq!(total, 2001 * room.points.len() as u64);
    // Every representative stays inside its cell: the map's points lie near the walls.
    for p in map.points() {
        let near_wall =
            (p.y_mm.abs() - 1500.0).abs() < 20.0 || (p.z_mm.abs() - 2000.0).abs() < 23.0;
        assert!(near_wall, "{p:?}");
    }
}

#[test]
fn non_finite_points_and_poses_are_left_out() {
    let mut map = LaserMap::with_cell(20.0);
    map.insert(&Pose2::default(), &profile(&[[f64::NAN, 0.0], [1.0, f64::INFINITY], [5.0, 5.0]]));
    map.insert(&Pose2::new(f64::NAN, 0.0, 0.0), &profile(&[[100.0, 100.0]]));
    assert_eq!(map.len(), 1);
    let mut features = FeatureMap::default();
    let bad = landmark(Vector3::new(f64::NAN, 0.0, 0.0), descriptor(0));
    let update = features.insert(&Pose2::default(), &view(vec![bad]));
    assert_eq!((features.len(), update.rejected), (0, 1));
}

#[test]
fn the_same_landmarks_from_two_poses_merge_with_two_observations() {
    let points: Vec<[f64; 3]> = (0..40)
        .map(|i| [2000.0 + 10.0 * f64::from(i), 150.0 * f64::from(i) - 3000.0, 200.0])
        .collect();
    let mut map = FeatureMap::default();
    let first = Pose2::new(0.0, 0.0, 0.0);
    let second = Pose2::new(600.0, -100.0, 0.4);
    let u1 = map.insert(&first, &seen_from(&first, &points));
    let u2 = map.insert(&second, &seen_from(&second, &points));
    assert_eq!((u1.added, u2.merged, u2.added), (40, 40, 0));
    assert_eq!(map.len(), 40);
    for (f, p) in map.features().zip(&points) {
        assert_eq!(f.observations, 2);
        assert!((f.position_mm - Vector3::from(*p)).norm() < 1e-6, "{f:?}");
    }
}

#[test]
fn different_descriptors_or_distant_places_do_not_merge() {
    let params = MapParams::default();
    let mut map = FeatureMap::new(&params);
    let here = Vector3::new(1500.0, 0.0, 100.0);
    map.insert(&Pose2::default(), &view(vec![landmark(here, descriptor(1))]));
    // Same place, another descriptor (distance well above 250).
    let other = descriptor(2);
    assert!(descriptor_distance(&descriptor(1), &other) > params.feature_max_descriptor_distance);
    map.insert(&Pose2::default(), &view(vec![landmark(here, other)]));
    // Same descriptor, twice the merge radius away.
    let away = here + Vector3::new(0.0, 2.0 * params.feature_merge_radius_mm, 0.0);
    map.insert(&Pose2::default(), &view(vec![landmark(away, descriptor(1))]));
    assert_eq!(map.len(), 3);
    assert!(map.features().all(|f| f.observations == 1));
    // Close enough in both: merged, the position now the mean.
    let near = here + Vector3::new(20.0, 0.0, 0.0);
    let update = map.insert(&Pose2::default(), &view(vec![landmark(near, descriptor(1))]));
    assert_eq!((update.merged, map.len()), (1, 3));
    let f = map.features().next().unwrap();
    assert_eq!(f.observations, 2);
    assert!((f.position_mm.x - 1510.0).abs() < 1e-9);
}

#[test]
fn one_view_gives_a_feature_at_most_one_observation() {
    let mut map = FeatureMap::default();
    let p = Vector3::new(1000.0, 0.0, 0.0);
    map.insert(&Pose2::default(), &view(vec![landmark(p, descriptor(5))]));
    let twins =
        vec![landmark(p, descriptor(5)), landmark(p + Vector3::new(5.0, 0.0, 0.0), descriptor(5))];
    let update = map.insert(&Pose2::default(), &view(twins));
    assert_eq!((update.merged, update.added, map.len()), (1, 1, 2));
}

#[test]
fn merged_features_that_drift_across_cells_are_still_found() {
    let params = MapParams { feature_merge_radius_mm: 50.0, ..MapParams::default() };
    let mut map = FeatureMap::new(&params);
    // Walk the same landmark across several grid cells, 40 mm a view: the running mean follows.
    for k in 0..20 {
        let p = Vector3::new(1000.0 + 40.0 * f64::from(k), 0.0, 0.0);
        map.insert(&Pose2::default(), &view(vec![landmark(p, descriptor(3))]));
    }
    assert!(map.len() < 20, "{} features", map.len());
    assert_eq!(map.features().map(|f| f.observations).sum::<u32>(), 20);
}

#[test]
fn params_validate_and_name_their_keys() {
    assert!(MapParams::default().validate("map").is_empty());
    let bad = MapParams {
        laser_cell_mm: 0.0,
        feature_merge_radius_mm: f64::NAN,
        feature_max_descriptor_distance: -1.0,
        feature_max: 5,
    };
    let keys: Vec<String> = bad.validate("map").into_iter().map(|(k, _)| k).collect();
    assert_eq!(
        keys,
        [
            "map.laser_cell_mm",
            "map.feature_merge_radius_mm",
            "map.feature_max_descriptor_distance",
            "map.feature_max"
        ]
    );
    let parsed: MapParams = toml::from_str("laser_cell_mm = 25.0").unwrap();
    assert_eq!(parsed.laser_cell_mm, 25.0);
    assert!(toml::from_str::<MapParams>("cell = 1.0").is_err());
}

#[test]
fn pictures_without_a_font_have_no_text_but_everything_else() {
    let mut laser = LaserMap::with_cell(20.0);
    laser.insert(&Pose2::default(), &profile(&[[1000.0, 0.0], [1000.0, 100.0], [1000.0, 200.0]]));
    let trajectory = vec![Pose2::default(), Pose2::new(400.0, 0.0, 0.3)];
    let panels = [Panel { title: "fusion".into(), laser: &laser, features: None, trajectory }];
    let style = PictureStyle::default();
    let figure = Figure { panels: &panels, ground_truth: None, style: &style, text: false };
    let svg = figure.svg((600, 600)).unwrap();
    assert!(!svg.contains("<text"));
    assert_eq!(svg.matches("<circle").count(), 3 + 2);
    assert_eq!(svg.matches(r##"fill="#0046AA""##).count(), 3);
}

#[test]
fn past_its_bound_the_map_forgets_the_least_recently_seen() {
    let params = MapParams { feature_max: 100, ..MapParams::default() };
    let mut map = FeatureMap::new(&params);
    // Landmarks 1 m apart (never merged), 30 new ones a view; the first view's landmarks are
    // seen again in every view, so they stay however many others come and go.
    let kept: Vec<[f64; 3]> = (0..30).map(|i| [1000.0, 1000.0 * f64::from(i), 0.0]).collect();
    let mut evicted = 0;
    for v in 0..20 {
        let mut points = kept.clone();
        points
            .extend((0..30).map(|i| [5000.0 + 1000.0 * f64::from(v), 1000.0 * f64::from(i), 0.0]));
        let update = map.insert(&Pose2::default(), &seen_from(&Pose2::default(), &points));
        evicted += update.evicted;
        assert!(map.len() <= 100, "view {v}: {} features", map.len());
    }
    assert!(evicted > 0);
    assert_eq!(map.features().filter(|f| f.observations == 20).count(), 30);
    // The newest view's landmarks are all there; the grid still finds every feature.
    assert!(map.features().filter(|f| f.last_seen_view == 19).count() >= 60);
    let again = map.insert(&Pose2::default(), &seen_from(&Pose2::default(), &kept));
    assert_eq!((again.merged, again.added), (30, 0));
}
