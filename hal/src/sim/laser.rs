//! The simulated laser structured-light range finder: the dim band-pass view of the world
//! (calibration boards included) plus the laser stripe, on the world and on boards, rendered
//! from the geometry. Perception has to find the stripe in
//! the pixels: nothing here hands it points.
//!
//! The fan is sampled densely in the calibrated laser plane from the emitter; each ray's
//! nearest hit is kept when the camera sees it (a ray cast back from the camera centre meets
//! nothing nearer), projected with the full distortion model, and splatted as a vertical
//! Gaussian profile, max-accumulated. Consecutive rays landing on the same surface are
//! interpolated per integer column, so the stripe centre in a column is where the geometry
//! puts it rather than where the nearest ray happened to land.

use super::board::{board_blocks, nearer_board_hit};
pub use super::laser_params::LaserSimParams;
use super::raycast::{Hit, RayCaster, Surface};
use super::render::{
    noise_key, par_each, quantize_row, surface_value, upsample_row, world_from_mount, View,
};
use super::texture::TextureCache;
use super::truth::GroundTruth;
use super::world::World;
use crate::camera::LaserLineCamera;
use crate::error::CameraError;
use crate::frame::{FrameMeta, LaserFrame};
use crate::geometry::{LaserCameraCalibration, Pose2};
use crate::image::GrayImage;
use nalgebra::{Isometry3, Vector3};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Where one laser ray met the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LaserHit {
    /// The lit point, map `[z, y, up]`, mm.
    pub point: Vector3<f64>,
    /// Distance from the emitter, mm.
    pub range_mm: f64,
    /// The surface lit.
    pub surface: Surface,
    /// |cos| of the angle between the ray and the surface normal.
    pub cos_incidence: f64,
}

/// The laser fan at `pose`: the emitter (map frame) and one entry per ray, right to left,
/// `None` where the ray meets nothing within `max_range_mm`. Empty when the laser plane is
/// unusable (zero normal, or a plane parallel to the robot's forward axis).
pub fn laser_fan(
    world: &World,
    calib: &LaserCameraCalibration,
    params: &LaserSimParams,
    pose: &Pose2,
) -> (Vector3<f64>, Vec<Option<LaserHit>>) {
    let robot = pose.to_isometry3();
    let emitter = robot * nalgebra::Point3::from(Vector3::from(params.emitter_mm));
    let Some((n_c, d_c)) = calib.laser_plane.normalized() else {
        return (emitter.coords, Vec::new());
    };
    let wfc = world_from_mount(pose, &calib.mount);
    let n = wfc.rotation * n_c;
    let d = d_c + n.dot(&wfc.translation.vector);
    let e = emitter.coords - n * (n.dot(&emitter.coords) - d);
    let fwd = robot.rotation * Vector3::x();
    let f = fwd - n * n.dot(&fwd);
    if f.norm() < 1e-6 {
        return (e, Vec::new());
    }
    let f = f.normalize();
    let mut l = n.cross(&f);
    if l.dot(&(robot.rotation * Vector3::y())) < 0.0 {
        l = -l;
    }
    let k = &calib.intrinsics;
    let hfov = 2.0 * (f64::from(k.width) * 0.5 / k.fx).atan();
    let half = params.fan_half_angle_deg.to_radians();
    let count = ((params.rays_per_column * f64::from(k.width) * 2.0 * half / hfov).ceil() as usize)
        .clamp(16, 100_000);
    let caster = RayCaster::new(world, e);
    let hits = (0..count)
        .map(|i| {
            let a = -half + 2.0 * half * i as f64 / (count - 1) as f64;
            let dir = f * a.cos() + l * a.sin();
            let hit = caster.cast_within(&dir, params.max_range_mm);
            // Boards are lit where they are nearer than the world (worlds without boards skip
            // this, so their fans do not change).
            let hit = if world.boards.is_empty() {
                hit
            } else {
                nearer_board_hit(&world.boards, &e, &dir, hit)
                    .filter(|h| h.distance_mm < params.max_range_mm)
            };
            hit.map(|h| LaserHit {
                point: h.point,
                range_mm: h.distance_mm,
                surface: h.surface,
                cos_incidence: h.cos_incidence,
            })
        })
        .collect();
    (e, hits)
}

/// A lit point as the camera sees it.
#[derive(Debug, Clone, Copy)]
struct Seen {
    u: f64,
    v: f64,
    intensity: f64,
    surface: Surface,
    range: f64,
}

/// Render one capture at `pose`: the laser-on image and, when `params.laser_off_frame`, the
/// laser-off image (same view, its own noise). Reproducible from `params.seed` and `seq`.
pub fn render_laser(
    world: &World,
    calib: &LaserCameraCalibration,
    params: &LaserSimParams,
    pose: &Pose2,
    seq: u64,
) -> (GrayImage, Option<GrayImage>) {
    let k = &calib.intrinsics;
    let size = (k.width, k.height);
    let w = k.width as usize;
    let wfc = world_from_mount(pose, &calib.mount);
    let gain = (params.ambient_level / 128.0) as f32;
    let sky = world.sky * gain;
    let step = params.ambient_subsample.max(1);
    let view = View::new(world, k, step, &wfc);
    let shade = |hit: Option<&Hit>, fp: f64, cache: &mut TextureCache| match hit {
        None => sky,
        Some(h) => surface_value(world, h, fp, cache) * gain * (0.6 + 0.4 * h.cos_incidence as f32),
    };
    let mut low = vec![0.0f32; view.width * view.height];
    let low_rows: Vec<_> = low.chunks_mut(view.width.max(1)).enumerate().collect();
    par_each(low_rows, TextureCache::default, |cache, (y, row)| {
        view.render_row(y, row, cache, &shade)
    });
    let seen = visible_stripe(world, calib, params, pose, &wfc);
    let mut stripe = vec![0.0f32; w * k.height as usize];
    splat_stripe(&mut stripe, size, &seen, params.stripe_sigma_px);
    let mut on = GrayImage::filled(size.0, size.1, 0);
    let mut off = params.laser_off_frame.then(|| GrayImage::filled(size.0, size.1, 0));
    let mut off_rows: Vec<Option<&mut [u8]>> = match off.as_mut() {
        Some(img) => img.as_mut_slice().chunks_mut(w.max(1)).map(Some).collect(),
        None => Vec::new(),
    };
    off_rows.resize_with(k.height as usize, || None);
    let rows: Vec<_> = on.as_mut_slice().chunks_mut(w.max(1)).zip(off_rows).enumerate().collect();
    let (sigma, seed) = (params.noise_sigma, params.seed);
    par_each(
        rows,
        || vec![0.0f32; w],
        |buf, (y, (on_row, off_row))| {
            upsample_row(&low, view.width, step, y, buf);
            if let Some(off_row) = off_row {
                quantize_row(buf, off_row, sigma, noise_key(seed, seq, 2, y));
            }
            let lit = stripe.get(y * w..(y + 1) * w).unwrap_or(&[]);
            buf.iter_mut().zip(lit).for_each(|(b, s)| *b += s);
            quantize_row(buf, on_row, sigma, noise_key(seed, seq, 1, y));
        },
    );
    (on, off)
}

/// The fan's hits that the camera sees, projected (with distortion), one per ray.
fn visible_stripe(
    world: &World,
    calib: &LaserCameraCalibration,
    params: &LaserSimParams,
    pose: &Pose2,
    wfc: &Isometry3<f64>,
) -> Vec<Option<Seen>> {
    let k = &calib.intrinsics;
    let cfw = wfc.inverse();
    let camera = RayCaster::new(world, wfc.translation.vector);
    // Beyond the image corners the distortion polynomial may fold back: do not project there.
    let r2_max = [
        (0.0, 0.0),
        (f64::from(k.width), 0.0),
        (0.0, f64::from(k.height)),
        (f64::from(k.width), f64::from(k.height)),
    ]
    .iter()
    .filter_map(|&(u, v)| k.unproject(u, v).map(|n| n.norm_squared()))
    .fold(0.0, f64::max)
        * 1.2;
    let (_, hits) = laser_fan(world, calib, params, pose);
    hits.into_iter()
        .map(|hit| {
            let h = hit?;
            let pc = cfw * nalgebra::Point3::from(h.point);
            if pc.z < 1.0 || (pc.x * pc.x + pc.y * pc.y) / (pc.z * pc.z) > r2_max {
                return None;
            }
            let tolerance = 1.0 + 0.002 * pc.coords.norm();
            if !camera.sees(&h.point, tolerance) {
                return None;
            }
            if board_blocks(&world.boards, &wfc.translation.vector, &h.point, tolerance) {
                return None;
            }
            let px = k.project(&pc.coords)?;
            Some(Seen {
                u: px.x,
                v: px.y,
                intensity: params.intensity(h.range_mm, h.cos_incidence),
                surface: h.surface,
                range: h.range_mm,
            })
        })
        .collect()
}

/// Draw the stripe into the zeroed `stripe`: Gaussian vertical profiles, max-accumulated, at
/// every integer column between consecutive samples of one surface, and at isolated samples'
/// columns.
fn splat_stripe(stripe: &mut [f32], size: (u32, u32), seen: &[Option<Seen>], sigma: f64) {
    let linked = |a: &Seen, b: &Seen| {
        a.surface == b.surface
            && (a.range - b.range).abs() < 30.0 + 0.03 * a.range
            && (a.u - b.u).abs() < 4.0
    };
    for (i, s) in seen.iter().enumerate() {
        let Some(a) = s else { continue };
        let next = seen.get(i + 1).copied().flatten().filter(|b| linked(a, b));
        let prev =
            i.checked_sub(1).and_then(|j| seen.get(j).copied().flatten()).filter(|b| linked(b, a));
        if let Some(b) = next {
            let (lo, hi) = (a.u.min(b.u), a.u.max(b.u));
            let mut x = lo.ceil();
            while x <= hi {
                let t = if (b.u - a.u).abs() > 1e-12 { (x - a.u) / (b.u - a.u) } else { 0.0 };
                let v = a.v + t * (b.v - a.v);
                let inten = a.intensity + t * (b.intensity - a.intensity);
                splat(stripe, size, x as i64, v, inten, sigma);
                x += 1.0;
            }
        }
        if next.is_none() || prev.is_none() {
            splat(stripe, size, a.u.round() as i64, a.v, a.intensity, sigma);
        }
    }
}

fn splat(stripe: &mut [f32], size: (u32, u32), x: i64, v: f64, intensity: f64, sigma: f64) {
    let (w, h) = (i64::from(size.0), i64::from(size.1));
    if x < 0 || x >= w || intensity <= 0.0 {
        return;
    }
    let lo = (v - 4.0 * sigma).floor().max(0.0) as i64;
    let hi = ((v + 4.0 * sigma).ceil() as i64).min(h - 1);
    for r in lo..=hi {
        let g = intensity * (-(r as f64 - v).powi(2) / (2.0 * sigma * sigma)).exp();
        if let Some(p) = stripe.get_mut((r * w + x) as usize) {
            *p = p.max(g as f32);
        }
    }
}

/// A fault injected into a simulated camera's capture (see [`SimCameraFaults`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraFault {
    /// The capture waits `after`, then fails with [`CameraError::Timeout`]: no frame, and the
    /// sequence number does not advance, as when a V4L2 device delivers no buffer in time.
    Timeout { after: Duration },
    /// The capture hangs this long, then delivers the frame it exposed when it began (pose and
    /// stamp of that moment): a frame stuck in the driver, late rather than lost. A consumer
    /// that takes it for a later request sees the world from where the robot was.
    Hang(Duration),
}

#[derive(Debug, Default)]
struct FaultQueue {
    pending: VecDeque<CameraFault>,
    injected: u64,
}

/// Fault injection for a simulated camera ([`SimLaserCamera::faults`],
/// [`super::stereo::SimStereoCamera::faults`]). Clones share the queue, so a test keeps one
/// while the camera captures on another thread. Each capture takes the next queued fault, in
/// the order given; with none queued the camera works normally.
#[derive(Debug, Clone, Default)]
pub struct SimCameraFaults(Arc<Mutex<FaultQueue>>);

impl SimCameraFaults {
    /// A queue with no faults.
    pub fn new() -> Self {
        SimCameraFaults::default()
    }

    fn queue(&self) -> std::sync::MutexGuard<'_, FaultQueue> {
        // The queue is plain data: a poisoned lock still holds a usable one.
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The next `n` captures (after the faults already queued) meet `fault`.
    pub fn fail_next(&self, n: usize, fault: CameraFault) {
        self.queue().pending.extend(std::iter::repeat_n(fault, n));
    }

    /// Faults queued that no capture has met yet.
    pub fn pending(&self) -> usize {
        self.queue().pending.len()
    }

    /// Captures that met a fault so far.
    pub fn injected(&self) -> u64 {
        self.queue().injected
    }

    /// Forget every queued fault.
    pub fn clear(&self) {
        self.queue().pending.clear();
    }

    /// Meet the next queued fault, if any, at the start of a capture of `device`: wait it out,
    /// then `Err` for a timeout, `Ok` for a hang (and when nothing is queued).
    pub(crate) fn before_capture(&self, device: &str) -> Result<(), CameraError> {
        let fault = {
            let mut q = self.queue();
            let fault = q.pending.pop_front();
            q.injected += u64::from(fault.is_some());
            fault
        };
        match fault {
            None => Ok(()),
            Some(CameraFault::Hang(d)) => {
                std::thread::sleep(d);
                Ok(())
            }
            Some(CameraFault::Timeout { after }) => {
                std::thread::sleep(after);
                let timeout_ms = u64::try_from(after.as_millis()).unwrap_or(u64::MAX);
                Err(CameraError::Timeout { device: device.into(), timeout_ms })
            }
        }
    }
}

/// The simulated laser camera: renders the world from the true pose at each capture.
#[derive(Debug)]
pub struct SimLaserCamera {
    world: Arc<World>,
    calib: LaserCameraCalibration,
    params: LaserSimParams,
    truth: GroundTruth,
    seq: u64,
    faults: SimCameraFaults,
}

impl SimLaserCamera {
    /// A camera seeing `world` from wherever `truth` says the robot is. Fails with
    /// [`CameraError::Unsupported`] on invalid parameters or an unusable calibration.
    pub fn new(
        world: Arc<World>,
        calib: LaserCameraCalibration,
        params: LaserSimParams,
        truth: GroundTruth,
    ) -> Result<Self, CameraError> {
        let mut problems = params.validate("");
        problems.extend(calib.intrinsics.problems("intrinsics"));
        if calib.laser_plane.normalized().is_none() {
            problems.push(("laser_plane.normal".into(), "must be a non-zero vector".into()));
        }
        if !problems.is_empty() {
            let reason = crate::problems::joined(&problems);
            return Err(CameraError::Unsupported { device: "sim:laser".into(), reason });
        }
        Ok(SimLaserCamera { world, calib, params, truth, seq: 0, faults: SimCameraFaults::new() })
    }

    /// This camera's fault injection (a shared handle: keep it, then move the camera away).
    pub fn faults(&self) -> SimCameraFaults {
        self.faults.clone()
    }
}

impl LaserLineCamera for SimLaserCamera {
    fn name(&self) -> &str {
        "sim:laser"
    }

    fn capture(&mut self) -> Result<LaserFrame, CameraError> {
        let pose = self.truth.get();
        let meta = FrameMeta { seq: self.seq, stamp: crate::clock::now() };
        self.faults.before_capture(self.name())?;
        let (laser_on, laser_off) =
            render_laser(&self.world, &self.calib, &self.params, &pose, self.seq);
        self.seq += 1;
        Ok(LaserFrame { meta, laser_on, laser_off })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod fault_tests {
    use super::*;
    use std::time::Instant;

    fn camera() -> SimLaserCamera {
        let text = "name = \"wall\"\n[[objects]]\nname = \"wall\"\nkind = \"wall\"\n\
                    closed = false\npolygon = [[1200, 6000], [1200, -6000]]\ntop_mm = 2400\n";
        let world = Arc::new(World::from_toml_str(text, "wall.toml").unwrap());
        let rig = crate::sim::default_rig();
        SimLaserCamera::new(world, rig.laser, LaserSimParams::default(), GroundTruth::default())
            .unwrap()
    }

    #[test]
    fn injected_timeouts_fail_after_their_wait_then_the_camera_recovers() {
        let mut cam = camera();
        let faults = cam.faults();
        faults.fail_next(2, CameraFault::Timeout { after: Duration::from_millis(30) });
        assert_eq!(faults.pending(), 2);
        // The camera runs on another thread, as the daemon's capture thread has it.
        let (results, cam) = std::thread::spawn(move || {
            let results: Vec<_> = (0..3)
                .map(|_| {
                    let t = Instant::now();
                    (cam.capture(), t.elapsed())
                })
                .collect();
            (results, cam)
        })
        .join()
        .unwrap();
        for (r, took) in &results[..2] {
            match r {
                Err(CameraError::Timeout { device, timeout_ms: 30 }) => {
                    assert_eq!(device, "sim:laser")
                }
                other => panic!("{other:?}"),
            }
            assert!(*took >= Duration::from_millis(30), "{took:?}");
        }
        // No frame was lost to the sequence numbers: the first good frame is 0.
        let frame = results[2].0.as_ref().unwrap();
        assert_eq!(frame.meta.seq, 0);
        assert_eq!((faults.pending(), faults.injected()), (0, 2));
        drop(cam);
    }

    #[test]
    fn a_hang_delays_the_frame_and_clear_forgets_faults() {
        let mut cam = camera();
        let faults = cam.faults();
        faults.fail_next(1, CameraFault::Hang(Duration::from_millis(60)));
        let (t, began) = (Instant::now(), crate::clock::now());
        let f = cam.capture().unwrap();
        assert!(t.elapsed() >= Duration::from_millis(60));
        // Exposed when the capture began: stamped then, not when it was delivered.
        assert_eq!(f.meta.seq, 0);
        assert!(f.meta.stamp.0 - began.0 < 40_000_000, "{:?} {began:?}", f.meta.stamp);
        faults.fail_next(5, CameraFault::Timeout { after: Duration::from_secs(10) });
        faults.clear();
        let t = Instant::now();
        assert_eq!(cam.capture().unwrap().meta.seq, 1);
        assert!(t.elapsed() < Duration::from_secs(5));
        assert_eq!(faults.injected(), 1);
    }
}
