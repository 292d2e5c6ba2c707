//! What the laser and stereo renderers share: ray models, the per-pixel loop on all cores,
//! surface lookup and sensor noise.

use super::raycast::{Hit, RayCaster, Surface};
use super::texture::{mix, TextureCache};
use super::world::World;
use crate::geometry::{Intrinsics, Mount, Pose2};
use crate::image::GrayImage;
use nalgebra::{Isometry3, Vector3};
use rand::{RngCore, SeedableRng};

/// Camera-to-map transform of a camera on the robot at `pose`.
pub(crate) fn world_from_camera(
    pose: &Pose2,
    robot_from_camera: &Isometry3<f64>,
) -> Isometry3<f64> {
    pose.to_isometry3() * robot_from_camera
}

/// As [`world_from_camera`] for a mounted camera.
pub(crate) fn world_from_mount(pose: &Pose2, mount: &Mount) -> Isometry3<f64> {
    world_from_camera(pose, &mount.robot_from_camera())
}

/// Normalized image coordinates of pixel centres: exact for a pinhole, and for a distorted
/// camera bilinear in a grid of exact unprojections (the inverse distortion is iterative and
/// too slow per pixel; it is smooth, so an 8-pixel grid is accurate to far below a pixel).
pub(crate) enum RayModel {
    Pinhole { fx: f64, fy: f64, cx: f64, cy: f64 },
    Grid { step: f64, cols: usize, xy: Vec<[f64; 2]> },
}

const GRID_STEP: usize = 8;

impl RayModel {
    pub(crate) fn new(k: &Intrinsics) -> RayModel {
        if k.distortion.iter().all(|&d| d == 0.0) {
            return RayModel::Pinhole { fx: k.fx, fy: k.fy, cx: k.cx, cy: k.cy };
        }
        let cols = k.width as usize / GRID_STEP + 2;
        let rows = k.height as usize / GRID_STEP + 2;
        let mut xy = Vec::with_capacity(cols * rows);
        for j in 0..rows {
            for i in 0..cols {
                let n = k.unproject((i * GRID_STEP) as f64, (j * GRID_STEP) as f64);
                xy.push([n.x, n.y]);
            }
        }
        RayModel::Grid { step: GRID_STEP as f64, cols, xy }
    }

    pub(crate) fn normalized(&self, u: f64, v: f64) -> [f64; 2] {
        match self {
            RayModel::Pinhole { fx, fy, cx, cy } => [(u - cx) / fx, (v - cy) / fy],
            RayModel::Grid { step, cols, xy } => {
                let (gx, gy) = (u / step, v / step);
                let (i, j) = (gx.floor().max(0.0) as usize, gy.floor().max(0.0) as usize);
                let (fx, fy) = (gx - i as f64, gy - j as f64);
                let at = |di: usize, dj: usize| {
                    xy.get((j + dj) * cols + i + di).copied().unwrap_or([0.0; 2])
                };
                let (a, b, c, d) = (at(0, 0), at(1, 0), at(0, 1), at(1, 1));
                let mut out = [0.0; 2];
                for k in 0..2 {
                    let top = a[k] + (b[k] - a[k]) * fx;
                    let bot = c[k] + (d[k] - c[k]) * fx;
                    out[k] = top + (bot - top) * fy;
                }
                out
            }
        }
    }
}

/// The raw texture value where `hit` landed, for a pixel covering `footprint_mm`.
pub(crate) fn surface_value(
    world: &World,
    hit: &Hit,
    footprint_mm: f64,
    cache: &mut TextureCache,
) -> f32 {
    let tex = match hit.surface {
        Surface::Floor => Some(&world.floor),
        Surface::Face(i) => world.faces.get(i).map(|f| &f.texture),
        Surface::Top(o) | Surface::Bottom(o) => world.objects.get(o).map(|ob| &ob.cap_texture),
    };
    tex.map_or(world.sky, |t| t.sample_cached(cache, hit.s_mm, hit.h_mm, footprint_mm))
}

/// Render an image of `size` values by casting a ray per pixel from the
/// camera at `world_from_cam`; `shade(hit, footprint_mm, cache)` turns a hit (or the sky) into
/// a value.
pub(crate) fn render_view<F>(
    world: &World,
    rays: &RayModel,
    size: (u32, u32),
    fx: f64,
    world_from_cam: &Isometry3<f64>,
    shade: F,
) -> Vec<f32>
where
    F: Fn(Option<&Hit>, f64, &mut TextureCache) -> f32 + Sync,
{
    render_view_step(world, rays, size, 1, fx, world_from_cam, shade)
}

/// As [`render_view`], one ray per `step × step` block, bilinearly interpolated back to
/// `size` (for the dim ambient view of the laser camera, where detail does not matter).
pub(crate) fn render_view_step<F>(
    world: &World,
    rays: &RayModel,
    size: (u32, u32),
    step: u32,
    fx: f64,
    world_from_cam: &Isometry3<f64>,
    shade: F,
) -> Vec<f32>
where
    F: Fn(Option<&Hit>, f64, &mut TextureCache) -> f32 + Sync,
{
    let step = step.max(1);
    let (w, h) = (size.0.div_ceil(step) as usize, size.1.div_ceil(step) as usize);
    let (k, c) = (f64::from(step), 0.5 * f64::from(step - 1));
    let caster = RayCaster::new(world, world_from_cam.translation.vector);
    let rot = world_from_cam.rotation.to_rotation_matrix();
    let mut out = vec![0.0f32; w * h];
    par_rows(&mut out, w.max(1), |y, row| {
        let mut cache = TextureCache::default();
        for (x, px) in row.iter_mut().enumerate() {
            let n = rays.normalized(x as f64 * k + c, y as f64 * k + c);
            let d = rot * Vector3::new(n[0], n[1], 1.0);
            let len = d.norm();
            let dir = d / len;
            let hit = caster.cast(&dir);
            // One pixel spans about distance / (fx · |ray|²) mm across the ray; grazing
            // surfaces stretch it.
            let footprint = hit
                .map_or(0.0, |h| k * h.distance_mm / (fx * len * len) / h.cos_incidence.max(0.15));
            *px = shade(hit.as_ref(), footprint, &mut cache);
        }
    });
    if step == 1 {
        return out;
    }
    upsample(&out, (w, h), size, step)
}

/// Bilinear interpolation of a `step`-subsampled image (samples at block centres) to `size`.
fn upsample(low: &[f32], (lw, lh): (usize, usize), size: (u32, u32), step: u32) -> Vec<f32> {
    let (w, h) = (size.0 as usize, size.1 as usize);
    let (k, c) = (f64::from(step), 0.5 * f64::from(step - 1));
    let at = |x: usize, y: usize| {
        low.get(y.min(lh.saturating_sub(1)) * lw + x.min(lw.saturating_sub(1)))
            .copied()
            .unwrap_or(0.0)
    };
    let mut out = vec![0.0f32; w * h];
    for (y, row) in out.chunks_mut(w.max(1)).enumerate() {
        let sy = ((y as f64 - c) / k).max(0.0);
        let (y0, fy) = (sy.floor() as usize, (sy - sy.floor()) as f32);
        for (x, px) in row.iter_mut().enumerate() {
            let sx = ((x as f64 - c) / k).max(0.0);
            let (x0, fx) = (sx.floor() as usize, (sx - sx.floor()) as f32);
            let top = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * fx;
            let bot = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * fx;
            *px = top + (bot - top) * fy;
        }
    }
    out
}

/// Run `f(row_index, row)` over the rows of `data` on all cores (rows interleaved, so cheap
/// sky rows and busy floor rows spread evenly).
pub(crate) fn par_rows<T: Send, F>(data: &mut [T], width: usize, f: F)
where
    F: Fn(usize, &mut [T]) + Sync,
{
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, 8);
    let mut lanes: Vec<Vec<(usize, &mut [T])>> = (0..threads).map(|_| Vec::new()).collect();
    for (y, row) in data.chunks_mut(width).enumerate() {
        if let Some(lane) = lanes.get_mut(y % threads) {
            lane.push((y, row));
        }
    }
    let f = &f;
    std::thread::scope(|s| {
        for lane in lanes {
            s.spawn(move || lane.into_iter().for_each(|(y, row)| f(y, row)));
        }
    });
}

/// Quantize `values` to a gray image with Gaussian-like sensor noise of `sigma` gray levels,
/// reproducible from `(seed, seq, tag)`. The noise is the sum of four uniform bytes
/// (Irwin–Hall, visually Gaussian, and much cheaper than a Box–Muller per pixel).
pub(crate) fn quantize(
    values: &[f32],
    size: (u32, u32),
    sigma: f64,
    seed: u64,
    seq: u64,
    tag: u64,
) -> GrayImage {
    let mut img = GrayImage::filled(size.0, size.1, 0);
    let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(mix(seed ^ mix(seq ^ mix(tag))));
    // Four bytes of mean 127.5 and variance (256² − 1) / 12 each.
    let scale = (sigma / (4.0f64 * (65536.0 - 1.0) / 12.0).sqrt()) as f32;
    let sum4 = |x: u64| {
        ((x & 0xff) + ((x >> 8) & 0xff) + ((x >> 16) & 0xff) + ((x >> 24) & 0xff)) as f32 - 510.0
    };
    let noisy = sigma > 0.0;
    for (chunk_out, chunk_in) in img.as_mut_slice().chunks_mut(2).zip(values.chunks(2)) {
        let r = if noisy { rng.next_u64() } else { 0 };
        for (k, (o, &v)) in chunk_out.iter_mut().zip(chunk_in).enumerate() {
            let n = if noisy { sum4(r >> (32 * k)) * scale } else { 0.0 };
            *o = (v + n).round().clamp(0.0, 255.0) as u8;
        }
    }
    img
}
