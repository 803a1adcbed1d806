#!/usr/bin/env bash
# Scaling of a study under mpirun on this machine: the table in docs/cluster.md.
#   cargo build --release --features mpi && docs/mpi_scaling.sh [study] [budget] [repeats]
# Prints: configuration, threads evaluating, wall time (s), evaluations/s, ms per evaluation
# (wall), ms per evaluation (simulation alone), from each run's summary.json.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=target/release/robosalmon
STUDY=${1:-studies/tendon_geometry.toml}
BUDGET=${2:-240}
REPEATS=${3:-3}
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
MPI=(mpirun --oversubscribe --bind-to none --mca btl self,vader)
[ "$(id -u)" = 0 ] && MPI+=(--allow-run-as-root)

measure() { # label jobs launcher...
  local label=$1 jobs=$2
  shift 2
  for _ in $(seq "$REPEATS"); do
    rm -rf "$OUT/run"
    "$@" "$BIN" run "$STUDY" --budget "$BUDGET" --jobs "$jobs" --out "$OUT/run" >/dev/null
    python3 - "$label" "$OUT/run/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[2]))
n = max(1, s["simulated_this_run"])
print(f'{sys.argv[1]:<34} {s["threads"]:>2} {s["wall_time_s"]:7.3f} {s["evaluations_per_s"]:7.1f} '
      f'{1e3 * s["wall_time_s"] / n:7.3f} {1e3 * s["simulation_time_s"] / n:7.3f}')
PY
  done
}

measure "1 process, 1 thread" 1 env
measure "1 process, 2 threads" 2 env
measure "1 rank (local evaluator)" 2 "${MPI[@]}" -n 1
measure "2 ranks: 1 worker x 1 thread" 1 "${MPI[@]}" -n 2
measure "2 ranks: 1 worker x 2 threads" 2 "${MPI[@]}" -n 2
measure "3 ranks: 2 workers x 1 thread" 1 "${MPI[@]}" -n 3
measure "3 ranks: 2 workers x 2 threads" 2 "${MPI[@]}" -n 3
measure "4 ranks: 3 workers x 1 thread" 1 "${MPI[@]}" -n 4
