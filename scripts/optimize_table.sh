#!/usr/bin/env bash
# Runs the default optimisation (and the online-GMM baseline) of every task
# over several seeds and prints the paper-style table (docs/performance.md):
# per run the deep-evaluated base and incumbent success, the training
# episodes until the incumbent first reached 80 %, wall and optimiser time.
#
#   scripts/optimize_table.sh [BIN] [OUT_DIR] [SEEDS] [METHODS]
# BIN defaults to build/bin/bopt-gmm, OUT_DIR to a fresh temporary directory,
# SEEDS to "0 1 2 3 4", METHODS to "bopt online-gmm". A method is "bopt" (the
# default update space), "online-gmm", or "bopt:OPS:BLOCK" for another update
# space, e.g. "bopt:weights+eig:state". Needs python3 to read the JSON output.
set -euo pipefail
bin=${1:-build/bin/bopt-gmm}
out=${2:-$(mktemp -d)}
seeds=${3:-0 1 2 3 4}
methods=${4:-bopt online-gmm}
bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
mkdir -p "$out"
cd "$out"
echo "| task | method | seed | base | incumbent | episodes to 80 % | wall s | optimiser s |"
echo "| --- | --- | --- | --- | --- | --- | --- | --- |"
for task in hatch drawer door; do
  for method in $methods; do
    for seed in $seeds; do
      extra=()
      [[ $method == online-gmm ]] && extra=(--baseline online-gmm)
      if [[ $method == bopt:* ]]; then
        IFS=: read -r _ ops block <<< "$method"
        extra=(--update "$ops" --block "$block")
      fi
      run="$task-${method//[:+]/-}-s$seed"
      "$bin" optimize --task "$task" --seed "$seed" --run "$run" --db table.db \
        --format json "${extra[@]}" > "$run.json" 2> "$run.log"
      "$bin" report --db table.db --run "$run" --format json > "$run.report.json"
      python3 - "$run.json" "$run.report.json" "$task" "$method" "$seed" <<'PY'
import json, sys
outcome = json.load(open(sys.argv[1]))
summary = json.load(open(sys.argv[2]))["runs"][0]["summary"]
to80 = summary["episodes_to_80"]
print("| %s | %s | %s | %.0f %% | %.0f %% | %s | %.1f | %.2f |" % (
    sys.argv[3], sys.argv[4], sys.argv[5], 100 * summary["base_success"],
    100 * summary["incumbent_success"], "never" if to80 is None else to80,
    outcome["call_seconds"], outcome["optimizer_seconds"]))
PY
    done
  done
done
