"""The vision path of src/vision, written with OpenCV's Python bindings and NumPy: the
baseline `benches/euroc_compare.sh` times the Rust implementation against.

It mirrors, step for step and with the defaults of config/dsloc.toml [vision.*] (except
max_features = 0: every SIFT feature is kept):

- rectify.rs: stereoRectify (CALIB_ZERO_DISPARITY, alpha 0) and initUndistortRectifyMap
  (CV_16SC2) once, then remap (INTER_LINEAR) of both images of every pair;
- sift.rs: SIFT(0, 3, 0.04, 10, 1.6) on the left image, then on the right (sequentially);
- landmarks.rs + matcher.rs: candidates within 1.5 px of the same row, disparity in
  [1, 250] px, scale ratio <= 1.5; ratio test 0.8 and distance <= 300 both ways, mutual best
  (BFMatcher.knnMatch(k=2) with the candidates as its mask, each way);
  triangulation into the robot frame (forward = camera z, left = -x, up = -y, through the
  rectified-to-left rotation R1ᵀ) and the 250-8000 mm depth gate;
- track.rs: each previous landmark projected with a zero-motion guess, candidates within
  60 px in the left image and in disparity, ratio 0.8 + mutual;
- egomotion.rs: MSAC over 2-point planar samples (threshold 2 px, up to 500 hypotheses, the
  0.999-confidence stop, samples 100 mm apart at least) scored by the stereo reprojection
  error both ways, then two rounds of Gauss-Newton (Huber 1 px, 10 iterations) on the inliers.

Usage: euroc_python.py [DIR]   (DIR holds mav0/; defaults to ../shared/data/euroc-v101-micro
relative to the repository). Prints each pair, the medians, and a final line
`python median_ms: remap=.. sift=.. stereo=.. egomotion=.. features=.. total=.. keypoints_per_image=..`
(features = remap + sift, the Rust side's `features`; stage times exclude reading the PNGs).

With OpenCV 4.6 (the version the Rust side links on Debian) it gives the Rust run's keypoints,
landmarks, matches, inliers and motions pair for pair; other versions' SIFT finds a few
different keypoints.
"""
import math
import re
import sys
import time
from pathlib import Path

import cv2
import numpy as np

SIFT = dict(nfeatures=0, nOctaveLayers=3, contrastThreshold=0.04, edgeThreshold=10, sigma=1.6)
ROW_TOL, MIN_DISP, MAX_DISP, MAX_SCALE = 1.5, 1.0, 250.0, 1.5
RATIO, MAX_DIST, MIN_DEPTH, MAX_DEPTH = 0.8, 300.0, 250.0, 8000.0
SEARCH_RADIUS, TRACK_RATIO, TRACK_MAX_DIST = 60.0, 0.8, 300.0
RANSAC_ITERS, CONFIDENCE, INLIER_PX, MIN_SPREAD = 500, 0.999, 2.0, 100.0
MIN_INLIERS, REFINE_ITERS, HUBER_PX, SEED = 3, 10, 1.0, 1
# Camera axes (x right, y down, z forward) in robot axes [forward, left, up].
ROBOT_FROM_CAMERA = np.array([[0.0, 0, 1], [-1, 0, 0], [0, -1, 0]])
MATCHER = cv2.BFMatcher(cv2.NORM_L2)


def read_sensor(path):
    """Intrinsics K, distortion, (width, height) and T_BS (metres) of an EuRoC sensor.yaml."""
    text = Path(path).read_text()
    # The first [...] after `key:` (T_BS's is under `data:`, past `cols:` and `rows:`).
    def lists(key):
        return [float(x) for x in re.search(rf"^{key}:[^\[]*\[([^\]]*)\]", text, re.M).group(1).split(",")]
    fu, fv, cu, cv = lists("intrinsics")
    width, height = (int(x) for x in lists("resolution"))
    K = np.array([[fu, 0, cu], [0, fv, cv], [0, 0, 1]])
    T_BS = np.array(lists("T_BS")).reshape(4, 4)
    return K, np.array(lists("distortion_coefficients")), (width, height), T_BS


class Rig:
    """The rectified pair (rectify.rs's RectifiedRig) and its remap tables."""

    def __init__(self, mav0):
        K1, D1, size, T_B0 = read_sensor(mav0 / "cam0" / "sensor.yaml")
        K2, D2, _, T_B1 = read_sensor(mav0 / "cam1" / "sensor.yaml")
        right_from_left = np.linalg.inv(T_B1) @ T_B0
        R, T = right_from_left[:3, :3], right_from_left[:3, 3:] * 1000.0  # T: 3×1, mm
        R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(
            K1, D1, K2, D2, size, R, T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=0)
        self.maps = [cv2.initUndistortRectifyMap(K, D, Rr, P, size, cv2.CV_16SC2)
                     for K, D, Rr, P in ((K1, D1, R1, P1), (K2, D2, R2, P2))]
        self.f, self.cx_l, self.cy, self.cx_r = P1[0, 0], P1[0, 2], P1[1, 2], P2[0, 2]
        self.baseline = -P2[0, 3] / P2[0, 0]
        self.M = ROBOT_FROM_CAMERA @ R1.T  # robot <- rectified left camera

    def triangulate(self, ul, v, ur):
        z = self.f * self.baseline / (ul - ur - (self.cx_l - self.cx_r))
        cam = np.stack([(ul - self.cx_l) * z / self.f, (v - self.cy) * z / self.f, z], axis=-1)
        return cam @ self.M.T, z

    def project(self, p):
        """[u_left, v, u_right] of robot-frame points (..., 3), and which are in front."""
        c = p @ self.M
        valid = c[..., 2] >= 1.0
        inv = self.f / np.where(valid, c[..., 2], 1.0)
        uvr = np.stack([c[..., 0] * inv + self.cx_l, c[..., 1] * inv + self.cy,
                        (c[..., 0] - self.baseline) * inv + self.cx_r], axis=-1)
        return uvr, valid


def mutual_matches(q, t, allowed, ratio, max_dist):
    """(query, train) index arrays: each the best of the other's allowed candidates (a uint8
    mask), passing the ratio test and the distance cap both ways; BFMatcher skips the rest."""
    def best(a, b, mask):
        index, ok = np.full(len(a), -1), np.zeros(len(a), bool)
        for m in MATCHER.knnMatch(a, b, k=2, mask=mask):
            if m:  # one candidate passes the ratio test
                second = m[1].distance if len(m) > 1 else math.inf
                index[m[0].queryIdx] = m[0].trainIdx
                ok[m[0].queryIdx] = m[0].distance <= max_dist and m[0].distance < ratio * second
        return index, ok

    if len(q) == 0 or len(t) == 0:
        return np.empty(0, int), np.empty(0, int)
    bq, ok_q = best(q, t, allowed)
    bt, ok_t = best(t, q, np.ascontiguousarray(allowed.T))
    i = np.flatnonzero(ok_q)
    i = i[(bt[bq[i]] == i) & ok_t[bq[i]]]
    return i, bq[i]


def stereo_landmarks(left, right, rig):
    """landmarks.rs: dict of arrays (observed [u_l, v, u_r], robot-frame position, descriptor)."""
    (pl, sl, dl), (pr, sr, dr) = left, right
    i, j = np.nonzero(np.abs(pl[:, None, 1] - pr[None, :, 1]) <= ROW_TOL)  # same row
    disparity = pl[i, 0] - pr[j, 0] - (rig.cx_l - rig.cx_r)
    scale = np.maximum(sl[i], sr[j]) / np.maximum(np.minimum(sl[i], sr[j]), 1e-3)
    ok = (disparity >= MIN_DISP) & (disparity <= MAX_DISP) & (scale <= MAX_SCALE)
    allowed = np.zeros((len(pl), len(pr)), np.uint8)
    allowed[i[ok], j[ok]] = 1
    i, j = mutual_matches(dl, dr, allowed, RATIO, MAX_DIST)
    v = 0.5 * (pl[i, 1] + pr[j, 1])
    pos, depth = rig.triangulate(pl[i, 0], v, pr[j, 0])
    keep = (depth >= MIN_DEPTH) & (depth <= MAX_DEPTH)
    i, j = i[keep], j[keep]
    return dict(obs=np.stack([pl[i, 0], v[keep], pr[j, 0]], axis=1), pos=pos[keep], desc=dl[i])


def match_views(prev, cur, rig):
    """track.rs with a zero-motion guess: (previous, current) index arrays."""
    uvr, valid = rig.project(prev["pos"])
    u, v, ur = uvr.T
    cu, cv, cur_r = cur["obs"][:, 0], cur["obs"][:, 1], cur["obs"][:, 2]
    near = np.hypot(cu[None, :] - u[:, None], cv[None, :] - v[:, None]) <= SEARCH_RADIUS
    same_disp = np.abs((u - ur)[:, None] - (cu - cur_r)[None, :]) <= SEARCH_RADIUS
    allowed = (near & same_disp & valid[:, None]).astype(np.uint8)
    return mutual_matches(prev["desc"], cur["desc"], allowed, TRACK_RATIO, TRACK_MAX_DIST)


def transform(m, xy):
    """Planar pose m = (Tz, Ty, θ) applied to points (..., 2) [forward, left]."""
    s, c = math.sin(m[2]), math.cos(m[2])
    return np.stack([m[0] + c * xy[..., 0] - s * xy[..., 1], m[1] + s * xy[..., 0] + c * xy[..., 1]], axis=-1)


def inverse(m):
    s, c = math.sin(m[2]), math.cos(m[2])
    return np.array([-(c * m[0] + s * m[1]), s * m[0] - c * m[1], -m[2]])


def residuals(m, P, rig):
    """Reprojection residuals (n, 6) both ways under motion m, and which are defined."""
    prev_seen = np.concatenate([transform(inverse(m), P["prev"][:, :2]), P["prev"][:, 2:]], axis=1)
    cur_seen = np.concatenate([transform(m, P["cur"][:, :2]), P["cur"][:, 2:]], axis=1)
    (c, vc), (p, vp) = rig.project(prev_seen), rig.project(cur_seen)
    return np.concatenate([c - P["cur_obs"], p - P["prev_obs"]], axis=1), vc & vp


def error2(m, P, rig):
    r, valid = residuals(m, P, rig)
    return np.where(valid, (r * r).sum(1) / 2.0, np.inf)


def from_two(P, a, b):
    """The planar motion with prev = m ⊕ cur for matches a and b (egomotion.rs's from_two)."""
    pa, pb, ca, cb = P["prev"][a, :2], P["prev"][b, :2], P["cur"][a, :2], P["cur"][b, :2]
    dp, dc = pb - pa, cb - ca
    if np.hypot(*dp) < MIN_SPREAD or np.hypot(*dc) < MIN_SPREAD:
        return None
    theta = math.atan2(dc[0] * dp[1] - dc[1] * dp[0], dc[0] * dp[0] + dc[1] * dp[1])
    mid_p, mid_c = (pa + pb) / 2, (ca + cb) / 2
    return np.append(mid_p - transform((0.0, 0.0, theta), mid_c), theta)


def ransac(P, rig, rng):
    n, thr2 = len(P["prev"]), INLIER_PX ** 2
    best_cost, best, needed, drawn = np.inf, None, RANSAC_ITERS, 0
    while drawn < needed:
        drawn += 1
        i = int(rng.integers(0, n))
        m = from_two(P, i, (i + int(rng.integers(1, n))) % n)
        if m is None:
            continue
        e2 = error2(m, P, rig)
        cost = np.minimum(e2, thr2).sum()
        if cost < best_cost:
            best_cost, best = cost, m
            w2 = (np.count_nonzero(e2 <= thr2) / n) ** 2
            if 0 < w2 < 1:
                k = math.ceil(math.log(1 - CONFIDENCE) / math.log(1 - w2))
                needed = max(min(needed, max(k, 1)), drawn)
            elif w2 >= 1:
                needed = drawn
    return best


def refine(m, P, rig):
    """Gauss-Newton with Huber weights, central-difference Jacobian."""
    steps = np.diag([1e-3, 1e-3, 1e-6])
    for _ in range(REFINE_ITERS):
        r0, valid = residuals(m, P, rig)
        cols = []
        for h in steps:
            (rp, vp), (rm, vm) = residuals(m + h, P, rig), residuals(m - h, P, rig)
            cols.append((rp - rm) / (2 * h.max()))
            valid &= vp & vm
        J, r = np.stack(cols, axis=-1)[valid], r0[valid]  # (n, 6, 3), (n, 6)
        w = np.where(np.abs(r) <= HUBER_PX, 1.0, HUBER_PX / np.maximum(np.abs(r), 1e-300))
        JtJ = np.einsum("nki,nk,nkj->ij", J, w, J) + 1e-9 * np.eye(3)
        delta = -np.linalg.solve(JtJ, np.einsum("nki,nk,nk->i", J, w, r))
        if not np.all(np.isfinite(delta)):
            break
        m = m + delta
        if abs(delta[0]) < 1e-4 and abs(delta[1]) < 1e-4 and abs(delta[2]) < 1e-8:
            break
    return m


def estimate_motion(prev, cur, qi, ti, rig):
    """egomotion.rs's estimate_motion: (motion, matched, inliers, rms px) or an error string."""
    P = dict(prev=prev["pos"][qi], cur=cur["pos"][ti], prev_obs=prev["obs"][qi], cur_obs=cur["obs"][ti])
    matched, thr2 = len(qi), INLIER_PX ** 2
    if matched < 2:
        return f"{matched} matches"
    m = ransac(P, rig, np.random.default_rng(SEED))
    if m is None:
        return "no hypothesis"
    for _ in range(2):
        inl = error2(m, P, rig) <= thr2
        if inl.sum() < MIN_INLIERS:
            return f"{inl.sum()} inliers"
        m = refine(m, {k: a[inl] for k, a in P.items()}, rig)
    e2 = error2(m, P, rig)
    inl = e2 <= thr2
    if inl.sum() < MIN_INLIERS:
        return f"{inl.sum()} inliers"
    return m, matched, int(inl.sum()), math.sqrt(e2[inl].sum() / (3 * inl.sum()))


def features(sift, image):
    kps, desc = sift.detectAndCompute(image, None)
    return (np.array([k.pt for k in kps], np.float64).reshape(-1, 2),
            np.array([k.size for k in kps], np.float32), desc.astype(np.float32).reshape(-1, 128))


def frames(mav0):
    """Timestamps both cameras have, in order, with the left and right image paths."""
    names = [dict(line.strip().split(",")[:2] for line in (mav0 / cam / "data.csv").read_text().splitlines()
                  if line.strip() and not line.startswith("#")) for cam in ("cam0", "cam1")]
    common = sorted(set(names[0]) & set(names[1]), key=int)
    return [(t, mav0 / "cam0" / "data" / names[0][t], mav0 / "cam1" / "data" / names[1][t]) for t in common]


def main():
    repo = Path(__file__).resolve().parent.parent
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else repo.parent / "shared/data/euroc-v101-micro"
    mav0 = root / "mav0" if (root / "mav0").is_dir() else root
    rig = Rig(mav0)
    sift = cv2.SIFT_create(**SIFT)
    print(f"OpenCV {cv2.__version__} (Python), {cv2.getNumThreads()} threads; f = {rig.f:.2f} px, "
          f"baseline = {rig.baseline:.2f} mm, cx = {rig.cx_l:.2f}/{rig.cx_r:.2f}, cy = {rig.cy:.2f}")
    stages = ("remap", "sift", "stereo", "egomotion")
    times = {s: [] for s in stages + ("features", "total")}
    keypoints, prev = [], None
    for n, (stamp, lpath, rpath) in enumerate(frames(mav0)):
        raw = [cv2.imread(str(p), cv2.IMREAD_GRAYSCALE) for p in (lpath, rpath)]
        t = [time.perf_counter()]
        rect = [cv2.remap(img, m1, m2, cv2.INTER_LINEAR) for img, (m1, m2) in zip(raw, rig.maps)]
        t.append(time.perf_counter())
        left, right = features(sift, rect[0]), features(sift, rect[1])
        t.append(time.perf_counter())
        view = stereo_landmarks(left, right, rig)
        t.append(time.perf_counter())
        if prev is not None:
            qi, ti = match_views(prev, view, rig)
            est = estimate_motion(prev, view, qi, ti, rig)
            t.append(time.perf_counter())
        ms = [1000 * (b - a) for a, b in zip(t, t[1:])]
        for s, x in zip(stages, ms):
            times[s].append(x)
        times["features"].append(ms[0] + ms[1])
        times["total"].append(sum(ms))
        keypoints.append((len(left[0]) + len(right[0])) / 2)
        line = (f"pair {n:2} {stamp}: keypoints {len(left[0])}/{len(right[0])}, "
                f"landmarks {len(view['pos'])}; ms " + " ".join(f"{s}={x:.2f}" for s, x in zip(stages, ms)))
        if prev is not None and isinstance(est, str):
            line += f"; no motion: {est}"
        elif prev is not None:
            m, matched, inliers, rms = est
            line += (f"; matched {matched}, inliers {inliers}, motion Tz={m[0]:+.3f} mm "
                     f"Ty={m[1]:+.3f} mm θ={math.degrees(m[2]):+.4f}°, rms {rms:.3f} px")
        print(line)
        prev = view
    # The upper middle value, as the Rust side takes it; egomotion over the pairs with a
    # previous view, total (the stages' sum) over every pair, as the Rust side.
    med = {s: sorted(x)[len(x) // 2] if x else float("nan") for s, x in times.items()}
    print(f"medians over {len(keypoints)} pairs; features = remap + sift (both images, one after the other)")
    print("python median_ms: " + " ".join(f"{s}={med[s]:.2f}" for s in times)
          + f" keypoints_per_image={sorted(keypoints)[len(keypoints) // 2]:.0f}")

if __name__ == "__main__":
    main()
