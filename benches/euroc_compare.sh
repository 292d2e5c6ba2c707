#!/usr/bin/env bash
# The Rust vision path against the same steps written with OpenCV's Python bindings
# (benches/euroc_python.py), on the EuRoC stereo pairs in DIR, in one invocation:
# Rust, Python, Rust, Python, then both sides' per-stage medians side by side.
#
# Usage: benches/euroc_compare.sh [DIR]
#   DIR holds mav0/ (default: ../shared/data/euroc-v101-micro relative to the repository).
# The Python side runs in a venv at target/pyvenv (numpy + opencv-python-headless from PyPI,
# made on first use); the Rust side is `cargo run --release -- vision euroc DIR --timing`
# (with `--max-features 0` when it has that option). `features` is remap + SIFT of both images
# (Rust: the two images in parallel threads; Python: one after the other).
# Each run's full output is kept in target/euroc-compare/.
#
# Environment: PYVENV (default target/pyvenv), PY_OPENCV and PY_NUMPY (pip specs, default
# opencv-python-headless and numpy: the newest). PyPI's OpenCV is not Debian's, which the
# Rust side links; to time the Python side on Debian's version, e.g. 4.6:
#   PYVENV=target/pyvenv-cv4.6 PY_OPENCV=opencv-python-headless==4.6.0.66 PY_NUMPY='numpy<2' \
#   benches/euroc_compare.sh
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dir=${1:-$repo/../shared/data/euroc-v101-micro}
[ -d "$dir" ] || { echo "euroc_compare: no dataset folder $dir" >&2; exit 2; }
dir=$(cd "$dir" && pwd)
cd "$repo"
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

venv=${PYVENV:-target/pyvenv}
py=$venv/bin/python
if ! "$py" -c 'import cv2, numpy' 2>/dev/null; then
    specs=("${PY_NUMPY:-numpy}" "${PY_OPENCV:-opencv-python-headless}")
    echo "== making the Python venv at $venv (${specs[*]})"
    python3 -m venv "$venv"
    "$py" -m pip install --quiet "${specs[@]}"
fi

logs=target/euroc-compare
mkdir -p "$logs"

echo "== building the Rust side (cargo build --release)"
rust_ok=1
if ! cargo build --release --quiet; then
    rust_ok=0
    echo "euroc_compare: cargo build --release failed; only the Python side will run" >&2
fi

# Every feature, as the Python side (max_features = 0), when the subcommand has the option.
rust_extra=()
if [ "$rust_ok" = 1 ] &&
    cargo run --release --quiet -- vision euroc --help 2>/dev/null | grep -q -- --max-features; then
    rust_extra=(--max-features 0)
fi

rust_lines=()
py_lines=()
# run_rust N / run_python N: one run, its output in $logs, its `... median_ms:` line kept.
run_rust() {
    local log=$logs/rust-$1.log line
    if [ "$rust_ok" = 1 ]; then
        cargo run --release --quiet -- vision euroc "$dir" --timing "${rust_extra[@]}" >"$log" 2>&1 || true
        line=$(grep -a '^rust median_ms:' "$log" | tail -n 1 || true)
        if [ -n "$line" ]; then
            rust_lines+=("$line")
            echo "rust   run $1: ${line#rust median_ms: }"
            return
        fi
    else
        echo "(not built)" >"$log"
    fi
    echo "rust   run $1: UNAVAILABLE - \`dsloc vision euroc DIR --timing\` printed no" \
         "'rust median_ms:' line (the subcommand may not exist yet); see $log:"
    tail -n 5 "$log" | sed 's/^/    | /'
}
run_python() {
    local log=$logs/python-$1.log line
    "$py" benches/euroc_python.py "$dir" >"$log" 2>&1 || true
    line=$(grep -a '^python median_ms:' "$log" | tail -n 1 || true)
    if [ -n "$line" ]; then
        py_lines+=("$line")
        echo "python run $1: ${line#python median_ms: }"
    else
        echo "python run $1: FAILED; see $log:"
        tail -n 5 "$log" | sed 's/^/    | /'
    fi
}

echo "== runs on $dir (alternating)"
run_rust 1
run_python 1
run_rust 2
run_python 2
load_after=$(cut -d' ' -f1-3 /proc/loadavg)

echo
echo "== machine"
echo "date:          $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
echo "cpu:           $(nproc) x $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo "load average:  $load_before (before)  $load_after (after)"
# Our own runs raise the average, so only the one before them (taken at the start) says
# whether others were busy.
if awk -v a="${load_before%% *}" 'BEGIN { exit !(a > 0.5) }'; then
    echo "WARNING:       the machine was busy before the runs (1-min load ${load_before%% *});" \
         "the times are inflated and noisy"
fi
echo "opencv:        Python cv2 $("$py" -c 'import cv2; print(cv2.__version__)')," \
     "Rust (Debian pkg-config opencv4) $(pkg-config --modversion opencv4 2>/dev/null || echo '?')"
echo "python/numpy:  $("$py" -c 'import sys, numpy; print(sys.version.split()[0], numpy.__version__)')"
echo "rustc:         $(rustc --version 2>/dev/null || echo '?')"

echo
echo "== medians per pair, ms (each run's median over the pairs; ratio = python / rust, means of the runs)"
RUST_LINES=$(printf '%s\n' "${rust_lines[@]+"${rust_lines[@]}"}") \
PY_LINES=$(printf '%s\n' "${py_lines[@]+"${py_lines[@]}"}") \
"$py" - <<'EOF'
import os, re

def runs(var):
    return [dict(re.findall(r"(\w+)=([-+\d.naN]+)", line.split(":", 1)[1]))
            for line in os.environ[var].splitlines() if line.strip()]

rust, py = runs("RUST_LINES"), runs("PY_LINES")
keys = ["remap", "sift", "features", "stereo", "egomotion", "total", "keypoints_per_image"]
cell = lambda r, k: f"{float(r[k]):9.2f}" if k in r else f"{'-':>9}"
head = "".join(f"{f'rust {i + 1}':>9}" for i in range(len(rust))) + \
       "".join(f"{f'py {i + 1}':>9}" for i in range(len(py)))
print(f"{'stage':<20}{head}{'py/rust':>9}")
for k in keys:
    row = "".join(cell(r, k) for r in rust) + "".join(cell(r, k) for r in py)
    mean = lambda rs: sum(float(r[k]) for r in rs) / len(rs) if rs and all(k in r for r in rs) else None
    mr, mp = mean(rust), mean(py)
    ratio = f"{mp / mr:9.2f}" if mr and mp is not None and k != "keypoints_per_image" else f"{'':>9}"
    print(f"{k:<20}{row}{ratio}")
if not rust:
    print("(no Rust numbers: the `vision euroc --timing` subcommand is missing or failed)")
EOF
