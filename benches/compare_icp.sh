#!/usr/bin/env bash
# dsloc's TrICP (and plain ICP) beside small_gicp and Open3D on the same scan pairs from the
# same guesses, in one command: the Intel Research Lab log (CARMEN) with config/intel.toml and
# with dsloc's defaults, and the simulated lab route. Prints one table each
# (benches/compare_icp.py: method, pairs, failures, median µs a pair, translation and rotation
# error median / RMSE / p90) and the machine's load.
#
# Usage: benches/compare_icp.sh        (or: make bench-peers)
# Environment: CARMEN_LOG (default ../shared/data/carmen/intel-corrected.log.gz relative to
# the repository), SIM_STEPS (moves along the lab route, default 100: five laps), SIM_SEED
# (default 1), OUT (default target/compare-icp: pairs files, trajectories, results.json).
#
# The peers run in target/peers-venv (`make peers-venv`: pinned small-gicp, open3d, numpy from
# PyPI). Intel errors are RPE by `dsloc eval-rpe` against the log's corrected poses (0.3-0.8 m
# travel or 10-40 degree turn pairs); simulator errors are per pair against the true motion.
set -euo pipefail

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$repo"
log=${CARMEN_LOG:-$repo/../shared/data/carmen/intel-corrected.log.gz}
steps=${SIM_STEPS:-100}
seed=${SIM_SEED:-1}
out=${OUT:-target/compare-icp}
[ -f "$log" ] || { echo "compare_icp: no CARMEN log $log (set CARMEN_LOG)" >&2; exit 2; }
load_before=$(cut -d' ' -f1-3 /proc/loadavg)

"${MAKE:-make}" --no-print-directory peers-venv
py=target/peers-venv/bin/python
echo "== building (cargo build --release)"
cargo build --release --quiet
dsloc=target/release/dsloc
mkdir -p "$out"

echo "== dsloc scanmatch on $log"
for cfg in intel defaults; do
    for icp in trimmed plain; do
        args=(scanmatch --carmen "$log" --icp "$icp" --out "$out/intel-$cfg-$icp.tum"
              --pairs-out "$out/intel-$cfg-$icp.jsonl" --reference-out "$out/intel-ref.tum")
        [ "$cfg" = intel ] && args+=(--config config/intel.toml)
        "$dsloc" "${args[@]}" | tail -n 1
    done
done

echo "== dsloc sim pairs: $steps moves along the lab route, seed $seed"
for icp in trimmed plain; do
    "$dsloc" sim pairs --config config/sim.toml --steps "$steps" --seed "$seed" --icp "$icp" \
        --out "$out/sim-$icp.jsonl"
done

rpe=(--min-travel-m 0.3 --max-travel-m 0.8 --min-rotation-deg 10 --max-rotation-deg 40)
echo
echo "== dsloc eval-rpe on scanmatch's own trajectory (TrICP, config/intel.toml), as a check"
"$dsloc" eval-rpe --reference "$out/intel-ref.tum" --estimate "$out/intel-intel-trimmed.tum" \
    "${rpe[@]}"

echo
"$py" benches/compare_icp.py --title "Intel, config/intel.toml" --config config/intel.toml \
    --pairs "dsloc TrICP=$out/intel-intel-trimmed.jsonl" \
    --pairs "dsloc plain ICP=$out/intel-intel-plain.jsonl" \
    --reference "$out/intel-ref.tum" --dsloc "$dsloc" --out-dir "$out/intel-tuned"
echo
"$py" benches/compare_icp.py --title "Intel, dsloc's defaults" \
    --pairs "dsloc TrICP=$out/intel-defaults-trimmed.jsonl" \
    --pairs "dsloc plain ICP=$out/intel-defaults-plain.jsonl" \
    --reference "$out/intel-ref.tum" --dsloc "$dsloc" --out-dir "$out/intel-defaults"
echo
"$py" benches/compare_icp.py --title "Simulator, lab route, $steps moves, seed $seed (config/sim.toml)" \
    --config config/sim.toml \
    --pairs "dsloc TrICP=$out/sim-trimmed.jsonl" --pairs "dsloc plain ICP=$out/sim-plain.jsonl" \
    --out-dir "$out/sim"

echo
echo "== machine"
echo "date:          $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
echo "cpu:           $(nproc) x $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo "load average:  $load_before (before)  $(cut -d' ' -f1-3 /proc/loadavg) (after)"
if awk -v a="${load_before%% *}" 'BEGIN { exit !(a > 0.5) }'; then
    echo "WARNING:       the machine was busy before the runs (1-min load ${load_before%% *});" \
         "the times are inflated and noisy"
fi
echo "python:        $("$py" -c 'import sys, numpy, open3d, small_gicp, importlib.metadata as m
print(sys.version.split()[0], "numpy", numpy.__version__, "open3d", open3d.__version__,
      "small_gicp", m.version("small_gicp"))')"
echo "rustc:         $(rustc --version 2>/dev/null || echo '?')"
