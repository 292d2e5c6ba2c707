#!/usr/bin/env python3
"""dsloc's TrICP beside other ICP libraries, on the same scan pairs from the same guesses.

Reads pairs files (JSON lines; format: src/cli/pairs.rs) written by
`dsloc scanmatch --pairs-out` (a CARMEN log) or `dsloc sim pairs` (the simulator), runs the
peers on every pair of the first file, and prints one table:

    method, pairs, failures, median µs a pair, then over the scored pairs the translation
    error median / RMSE / p90 (mm) and the rotation error median / RMSE / p90 (degrees)

Rows:

- dsloc: one row per `--pairs NAME=FILE` (e.g. TrICP and plain ICP), from the file's own
  estimates and `time_us` (the model's k-d tree with its normals, and the alignment).
- small_gicp ICP: `small_gicp.align(target, source, tree, registration_type='ICP')`.
- Open3D ICP: `o3d.pipelines.registration.registration_icp` with
  TransformationEstimationPointToPoint.
- small_gicp / Open3D point-to-plane (`PLANE_ICP`, TransformationEstimationPointToPlane).
  A 3-D normal of points on the plane z = 0 is (0, 0, 1), useless here, so the target is
  extruded into three layers, z = -h, 0, +h (h = the median spacing of consecutive model
  points, at most a quarter of the normal radius), and each library's own `estimate_normals`
  runs on that: the normals come out horizontal, perpendicular to the local line, as dsloc's
  point-to-line normals are.
  Open3D (neighbours within dsloc's normal radius, at most 30, its default count): the middle
  layer's normals, made exactly horizontal ((nx, ny, 0) normalised; zero where the estimate
  was not horizontal), are set on the 2-D target, so its Gauss-Newton step leaves z, roll and
  pitch exactly alone.
  small_gicp (30 nearest neighbours, about 10 a layer) has no normal setter in Python, so the
  three-layer cloud is its target: each source point's nearest neighbour is a middle-layer
  point, so the residuals are those of the 2-D target, but the tree is 3x larger; its
  Levenberg-Marquardt damping holds the unconstrained z, roll and pitch.

Settings, from the dsloc configuration (`--config`, else dsloc's defaults): every peer's
correspondence distance is `laser.tricp.max_correspondence_mm` (dsloc's gate), its iteration
cap `max_iterations`, and a pair fails when fewer than `min_points` correspondences remain.
small_gicp also fails a pair that did not converge (translation step < 0.1 mm, rotation step
< 1e-4 rad, finer than the errors measured; its defaults, 1 mm and 0.1 degree, are not).
Open3D reports no convergence (its criteria here: relative fitness 1e-6, relative RMSE 5e-5,
about dsloc's relative MSE change of 1e-4). A result that left the plane (|z| > 1 cm, or the z
axis tilted by more than 1 degree) fails too. A failed pair takes the guess, as in dsloc.

Timing: points are embedded at z = 0 as N x 3 arrays before the clock starts; each library's
clouds, k-d tree and normals are built inside the timed call (dsloc's time includes its model
tree). One thread each (`--threads`; dsloc is single-threaded). Python's call overhead (a few
µs) is in the peers' times.

Errors: when every pair has `truth` (simulator), each pair's motion (a failed pair's: the
guess) against it directly, E = truth^-1 * motion, |E.t| and |E.theta|. Otherwise each
method's trajectory (the pair motions composed) is written as TUM to `--out-dir` and scored by
`dsloc eval-rpe --json` against `--reference` (travel and turn limits passed through), the
same way for every method. `--no-peers` prints the dsloc rows only (no NumPy needed).

Usage:
    compare_icp.py --pairs "dsloc TrICP=trimmed.jsonl" --pairs "dsloc plain=plain.jsonl" \
        [--config config/intel.toml] [--reference ref.tum --dsloc target/release/dsloc] \
        [--out-dir DIR] [--title TEXT] [--no-peers]
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

# dsloc's [laser.tricp] defaults (src/laser/tricp.rs).
DEFAULTS = dict(max_correspondence_mm=150.0, normal_radius_mm=40.0, max_iterations=50,
                min_points=20)


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pairs", action="append", required=True, metavar="NAME=FILE",
                   help="a dsloc pairs file and its row's name; the peers run on the first")
    p.add_argument("--config", type=Path, help="dsloc configuration: [laser.tricp]")
    p.add_argument("--reference", type=Path, help="TUM or CARMEN reference for eval-rpe")
    p.add_argument("--dsloc", default="target/release/dsloc", help="the dsloc binary")
    p.add_argument("--out-dir", type=Path, default=Path("target/compare-icp"))
    p.add_argument("--title", default=None)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--no-peers", action="store_true", help="the dsloc rows only")
    p.add_argument("--min-travel-m", default="0.3")
    p.add_argument("--max-travel-m", default="0.8")
    p.add_argument("--min-rotation-deg", default="10")
    p.add_argument("--max-rotation-deg", default="40")
    return p.parse_args()


def tricp_params(config):
    params = dict(DEFAULTS)
    if config is not None:
        import tomllib  # Python 3.11+

        with open(config, "rb") as f:
            tricp = tomllib.load(f).get("laser", {}).get("tricp", {})
        params.update({k: tricp[k] for k in DEFAULTS if k in tricp})
    return params


def read_pairs(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


# Planar motions [x, y, theta]: compose, invert, 4x4.
def compose(a, b):
    c, s = math.cos(a[2]), math.sin(a[2])
    return [a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], a[2] + b[2]]


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return [-c * a[0] - s * a[1], s * a[0] - c * a[1], -a[2]]


def wrap(t):
    return math.atan2(math.sin(t), math.cos(t))


def matrix(m, np):
    c, s = math.cos(m[2]), math.sin(m[2])
    return np.array([[c, -s, 0, m[0]], [s, c, 0, m[1]], [0, 0, 1, 0], [0, 0, 0, 1]], float)


def planar(T):
    """[x, y, theta] of a 4x4 T_target_source, or None when it left the plane."""
    if abs(T[2, 3]) > 0.01 or T[2, 2] < math.cos(math.radians(1.0)):
        return None
    return [float(T[0, 3]), float(T[1, 3]), math.atan2(T[1, 0], T[0, 0])]


def stats(values):
    """Median, RMSE, p90 (linear interpolation, as dsloc's eval)."""
    if not values:
        return (math.nan,) * 3
    v = sorted(values)
    n = len(v)

    def q(f):
        pos = f * (n - 1)
        lo, hi = math.floor(pos), min(math.ceil(pos), n - 1)
        return v[lo] + (pos - lo) * (v[hi] - v[lo])

    return q(0.5), math.sqrt(sum(x * x for x in v) / n), q(0.9)


def median(values):
    return stats(values)[0]


class Peers:
    """The peer methods: each maps (model N x 3, data M x 3, guess 4x4) to (motion or None)."""

    def __init__(self, params, threads):
        import numpy as np
        import open3d as o3d
        import small_gicp
        self.np, self.o3d, self.sg = np, o3d, small_gicp
        self.reg = o3d.pipelines.registration
        self.gate = params["max_correspondence_mm"] / 1000.0
        self.radius = params["normal_radius_mm"] / 1000.0
        self.iters = int(params["max_iterations"])
        self.min_points = int(params["min_points"])
        self.threads = threads
        self.criteria = self.reg.ICPConvergenceCriteria(
            relative_fitness=1e-6, relative_rmse=5e-5, max_iteration=self.iters)
        self.p2p = self.reg.TransformationEstimationPointToPoint()
        self.p2l = self.reg.TransformationEstimationPointToPlane()
        self.methods = {
            "small_gicp ICP": lambda m, d, g: self.small_gicp(m, d, g, "ICP"),
            "Open3D ICP": lambda m, d, g: self.open3d(m, d, g, False),
            "small_gicp point-to-plane": lambda m, d, g: self.small_gicp(m, d, g, "PLANE_ICP"),
            "Open3D point-to-plane": lambda m, d, g: self.open3d(m, d, g, True),
        }

    def layers(self, pts):
        """The points at z = -h, 0, +h: the middle layer is rows n..2n."""
        np = self.np
        spacing = np.median(np.linalg.norm(np.diff(pts, axis=0), axis=1)) if len(pts) > 1 else 0
        h = min(float(spacing), self.radius / 4.0) or self.radius / 4.0
        return np.concatenate([pts + [0, 0, -h], pts, pts + [0, 0, h]])

    def small_gicp(self, model, data, guess, kind):
        sg = self.sg
        if kind == "PLANE_ICP":
            target = sg.PointCloud(self.layers(model))
            tree = sg.KdTree(target, self.threads)
            sg.estimate_normals(target, tree, num_neighbors=30, num_threads=self.threads)
        else:
            target = sg.PointCloud(model)
            tree = sg.KdTree(target, self.threads)
        source = sg.PointCloud(data)
        r = sg.align(target, source, tree, init_T_target_source=guess, registration_type=kind,
                     max_correspondence_distance=self.gate, num_threads=self.threads,
                     max_iterations=self.iters, rotation_epsilon=1e-4, translation_epsilon=1e-4)
        if not r.converged or r.num_inliers < self.min_points:
            return None
        return planar(r.T_target_source)

    def open3d(self, model, data, guess, plane):
        o3d = self.o3d
        v3 = o3d.utility.Vector3dVector
        target = o3d.geometry.PointCloud(v3(model))
        if plane:
            thick = o3d.geometry.PointCloud(v3(self.layers(model)))
            thick.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(self.radius, 30))
            np, n = self.np, len(model)
            nrm = np.asarray(thick.normals)[n:2 * n].copy()
            nrm[:, 2] = 0.0
            norm = np.linalg.norm(nrm, axis=1, keepdims=True)
            target.normals = v3(np.where(norm > 0.5, nrm / np.maximum(norm, 1e-12), 0.0))
        source = o3d.geometry.PointCloud(v3(data))
        r = self.reg.registration_icp(source, target, self.gate, guess,
                                      self.p2l if plane else self.p2p, self.criteria)
        if len(r.correspondence_set) < self.min_points:
            return None
        return planar(r.transformation)


def run_peers(pairs, peers):
    """Per method: the motion used for each pair (None on failure) and the times, µs."""
    np = peers.np
    embed = lambda pts: np.column_stack([np.asarray(pts, float).reshape(-1, 2),
                                         np.zeros(len(pts))])
    out = {name: ([], []) for name in peers.methods}
    for p in pairs:
        model, data, guess = embed(p["model"]), embed(p["data"]), matrix(p["guess"], np)
        for name, method in peers.methods.items():
            t0 = time.perf_counter_ns()
            try:
                motion = method(model, data, guess)
            except Exception as e:  # a library's error fails the pair
                print(f"{name}: pair {p['pair']}: {e}", file=sys.stderr)
                motion = None
            us = (time.perf_counter_ns() - t0) / 1e3
            if motion is not None and not all(math.isfinite(x) for x in motion):
                motion = None
            out[name][0].append(motion)
            out[name][1].append(us)
    return out


def dsloc_row(pairs):
    motions = [p["estimate"] if p["used"] == "icp" else None for p in pairs]
    return motions, [float(p["time_us"]) for p in pairs]


def write_tum(path, pairs, motions):
    """The pair motions composed from the identity (a failed pair takes its guess)."""
    pose = [0.0, 0.0, 0.0]
    lines = ["# timestamp x y z qx qy qz qw"]
    rows = [(pairs[0]["model_t"], pose)]
    for p, m in zip(pairs, motions):
        pose = compose(pose, m if m is not None else p["guess"])
        rows.append((p["data_t"], pose))
    for t, (x, y, th) in rows:
        lines.append(f"{t:.6f} {x:.6f} {y:.6f} 0 0 0 {math.sin(th / 2):.9f} {math.cos(th / 2):.9f}")
    path.write_text("\n".join(lines) + "\n")


def truth_errors(pairs, motions):
    """Per pair |E.t| (mm) and |E.theta| (degrees), E = truth^-1 * used motion."""
    t_err, r_err = [], []
    for p, m in zip(pairs, motions):
        e = compose(inverse(p["truth"]), m if m is not None else p["guess"])
        t_err.append(math.hypot(e[0], e[1]) * 1000.0)
        r_err.append(abs(math.degrees(wrap(e[2]))))
    return t_err, r_err


def rpe(args, tum):
    cmd = [args.dsloc, "eval-rpe", "--reference", str(args.reference), "--estimate", str(tum),
           "--min-travel-m", args.min_travel_m, "--max-travel-m", args.max_travel_m,
           "--min-rotation-deg", args.min_rotation_deg,
           "--max-rotation-deg", args.max_rotation_deg, "--json"]
    r = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    t, d = r["translation_m"], r["rotation_deg"]
    return (r["pairs"], (t["median"] * 1e3, t["rmse"] * 1e3, t["p90"] * 1e3),
            (d["median"], d["rmse"], d["p90"]))


def main():
    args = parse_args()
    os.environ["OMP_NUM_THREADS"] = str(args.threads)  # before Open3D loads OpenMP
    params = tricp_params(args.config)
    files = []
    for spec in args.pairs:
        name, sep, path = spec.partition("=")
        if not sep:
            sys.exit(f"compare_icp: --pairs wants NAME=FILE, not {spec!r}")
        files.append((name, read_pairs(path)))
    pairs = files[0][1]
    if not pairs:
        sys.exit("compare_icp: no pairs")
    for name, other in files[1:]:
        same = len(other) == len(pairs) and all(
            a["guess"] == b["guess"] and len(a["data"]) == len(b["data"])
            for a, b in zip(pairs, other))
        if not same:
            sys.exit(f"compare_icp: {name}'s pairs are not those of {files[0][0]}")
    chained = all(a["data_scan"] == b["model_scan"] for a, b in zip(pairs, pairs[1:]))
    with_truth = all("truth" in p for p in pairs)
    if not with_truth and args.reference is None:
        sys.exit("compare_icp: the pairs have no truth; give --reference (and --dsloc)")
    if not with_truth and not chained:
        sys.exit("compare_icp: the pairs are not consecutive; their trajectory has gaps")

    rows = [(name, *dsloc_row(p)) for name, p in files]
    if not args.no_peers:
        peers = Peers(params, args.threads)
        rows += [(name, m, t) for name, (m, t) in run_peers(pairs, peers).items()]

    args.out_dir.mkdir(parents=True, exist_ok=True)
    results = []
    for name, motions, times in rows:
        r = dict(method=name, pairs=len(motions), failures=sum(m is None for m in motions),
                 median_us=median(times))
        tum = args.out_dir / (name.replace(" ", "_").replace("/", "_") + ".tum")
        if chained:
            write_tum(tum, pairs, motions)
        if with_truth:
            t, d = truth_errors(pairs, motions)
            r.update(scored=len(t), t_mm=stats(t), r_deg=stats(d))
        else:
            r["scored"], r["t_mm"], r["r_deg"] = rpe(args, tum)
        results.append(r)

    (args.out_dir / "results.json").write_text(json.dumps(dict(
        title=args.title, params=params, threads=args.threads,
        errors="per pair against truth" if with_truth else "eval-rpe against the reference",
        rows=results), indent=1) + "\n")
    print_table(args, params, with_truth, results)


def print_table(args, params, with_truth, results):
    if args.title:
        print(f"== {args.title}")
    what = ("per-pair error against the truth" if with_truth else
            f"RPE by dsloc eval-rpe ({args.min_travel_m}-{args.max_travel_m} m, "
            f"{args.min_rotation_deg}-{args.max_rotation_deg} deg pairs)")
    print(f"{what}; peers' gate {params['max_correspondence_mm']:g} mm, normal radius "
          f"{params['normal_radius_mm']:g} mm, <= {params['max_iterations']} iterations, "
          f"{args.threads} thread(s)")
    head = (f"{'method':<26} {'pairs':>5} {'fail':>4} {'med µs':>7} {'scored':>6} | "
            f"{'t med':>7} {'t RMSE':>7} {'t p90':>7} mm | {'r med':>6} {'r RMSE':>6} "
            f"{'r p90':>6} deg")
    print(head)
    print("-" * len(head))
    for r in results:
        t, d = r["t_mm"], r["r_deg"]
        print(f"{r['method']:<26} {r['pairs']:>5} {r['failures']:>4} {r['median_us']:>7.0f} "
              f"{r['scored']:>6} | {t[0]:>7.2f} {t[1]:>7.2f} {t[2]:>7.2f}    | "
              f"{d[0]:>6.3f} {d[1]:>6.3f} {d[2]:>6.3f}")
    ours, peers = results[0], [r for r in results if not r["method"].startswith("dsloc")]
    if peers:
        fastest = min(peers, key=lambda r: r["median_us"])
        best_t = min(peers, key=lambda r: r["t_mm"][1])
        best_r = min(peers, key=lambda r: r["r_deg"][1])
        print(f"{ours['method']}: {fastest['median_us'] / ours['median_us']:.2f}x the speed of "
              f"the fastest peer ({fastest['method']}); translation RMSE "
              f"{ours['t_mm'][1]:.2f} vs best peer {best_t['t_mm'][1]:.2f} mm "
              f"({best_t['method']}), rotation RMSE {ours['r_deg'][1]:.3f} vs "
              f"{best_r['r_deg'][1]:.3f} deg ({best_r['method']})")


if __name__ == "__main__":
    main()
