#!/usr/bin/env bash
# Runs the optimiser benchmark matrix of docs/optimizer.md and summarises it.
#
#   scripts/bench_optimizer.sh [--bench PATH] [--out DIR] [--seeds N] [--only REGEX]
#       runs every configuration (one process at a time: the timings are
#       single-core figures) and writes DIR/<config>.csv, then the summary.
#   scripts/bench_optimizer.sh --summarise FILE.csv...
#       prints the summary of existing CSV files only.
#
# Summary: per function, dims, strategy and budget, the median and quartiles
# (linear interpolation) over seeds of best_so_far at the budget, of the final
# recommendation's value (true p for noisy-binary), and of ask+tell time.
set -euo pipefail

summarise() {
  /usr/bin/python3 - "$@" <<'PY'
import csv, sys, collections

def quantile(values, q):
    v = sorted(values)
    if not v:
        return float("nan")
    pos = (len(v) - 1) * q
    lo = int(pos)
    hi = min(lo + 1, len(v) - 1)
    return v[lo] + (v[hi] - v[lo]) * (pos - lo)

def fmt(values):
    return "%.4g [%.4g, %.4g]" % (quantile(values, 0.5), quantile(values, 0.25), quantile(values, 0.75))

runs = collections.defaultdict(dict)   # (file, function, dims, strategy, seed) -> data
for path in sys.argv[1:]:
    with open(path) as f:
        for row in csv.reader(f):
            if not row or row[0] == "function":
                continue
            key = (path, row[0], int(row[1]), row[2], int(row[3]))
            run = runs[key]
            if row[4] == "recommended":
                run["recommended"] = float(row[10]) if row[0] == "noisy-binary" else float(row[5])
                run["recommended_x"] = row[9]
            else:
                e = int(row[4])
                run.setdefault("best", {})[e] = float(row[6])
                run.setdefault("time", {})[e] = float(row[7]) + float(row[8])

groups = collections.defaultdict(list)
for (path, function, dims, strategy, seed), run in runs.items():
    groups[(path, function, dims, strategy)].append(run)

print("%-34s %-13s %4s %-8s %5s %6s  %-28s %-28s %-24s" % (
    "file", "function", "D", "strategy", "seeds", "budget", "best_so_far med [q1, q3]",
    "recommended med [q1, q3]", "ask+tell ms (last 10 %)"))
for (path, function, dims, strategy), rs in sorted(groups.items()):
    budget = max(max(r.get("best", {0: 0}).keys()) for r in rs)
    checkpoints = sorted({b for b in (50, 62, 100, 200, 300) if b < budget} | {budget})
    for b in checkpoints:
        bests = [r["best"][b] for r in rs if b in r.get("best", {})]
        recs = [r["recommended"] for r in rs if "recommended" in r] if b == budget else []
        tail = [t for r in rs for e, t in r.get("time", {}).items() if e > 0.9 * b and e <= b]
        print("%-34s %-13s %4d %-8s %5d %6d  %-28s %-28s %-24s" % (
            path.split("/")[-1][:34], function, dims, strategy, len(rs), b, fmt(bests),
            fmt(recs) if recs else "-", fmt(tail) if tail else "-"))
PY
}

if [[ "${1:-}" == "--summarise" ]]; then
  shift
  summarise "$@"
  exit 0
fi

bench="$(dirname "$0")/../build/bin/bopt-gmm-bench"
out="bench-optimizer"
seeds=20
only="."
while [[ $# -gt 0 ]]; do
  case "$1" in
    --bench) bench="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --seeds) seeds="$2"; shift 2 ;;
    --only) only="$2"; shift 2 ;;
    *) echo "unknown option $1" >&2; exit 2 ;;
  esac
done
mkdir -p "$out"

# name | strategies | arguments. Deterministic functions run without the
# default point, as SMAC3's facades do by default (Scenario.use_default_config
# is False); smaller budgets are separate runs because the initial design
# depends on the budget.
matrix=(
  "branin-100|smac smac-exact random|--function branin --dims 2 --budget 100 --no-default"
  "branin-200|smac smac-exact random|--function branin --dims 2 --budget 200 --no-default"
  "hartmann6-100|smac smac-exact random|--function hartmann6 --dims 6 --budget 100 --no-default"
  "hartmann6-200|smac smac-exact random|--function hartmann6 --dims 6 --budget 200 --no-default"
  "ackley30-100|smac smac-exact random|--function ackley --dims 30 --budget 100 --no-default"
  "ackley30-200|smac smac-exact random|--function ackley --dims 30 --budget 200 --no-default"
  "ackley50-100|smac smac-exact random|--function ackley --dims 50 --budget 100 --no-default"
  "ackley50-200|smac smac-exact random|--function ackley --dims 50 --budget 200 --no-default"
  "noisy-A35|smac smac-exact random|--function noisy-binary --dims 35 --width 0.35 --p0 0.3 --active 35 --budget 62"
  "noisy-A5|smac smac-exact random|--function noisy-binary --dims 35 --width 0.35 --p0 0.3 --active 5 --budget 62"
  # SMAC3 as the reference implementation ran it: lowest observed cost, with
  # and without the centre, against random search with the same rule.
  "noisy-A35-smacrule|smac-exact random|--function noisy-binary --dims 35 --width 0.35 --p0 0.3 --active 35 --budget 62 --recommend observed"
  "noisy-A35-smacrule-nodefault|smac-exact random|--function noisy-binary --dims 35 --width 0.35 --p0 0.3 --active 35 --budget 62 --recommend observed --no-default"
)
files=()
for entry in "${matrix[@]}"; do
  IFS='|' read -r base strategies args <<< "$entry"
  for strategy in $strategies; do
    name="$base-$strategy"
    [[ "$name" =~ $only ]] || continue
    echo "running $name" >&2
    # shellcheck disable=SC2086
    "$bench" optimizer $args --seeds "$seeds" --strategy "$strategy" > "$out/$name.csv"
    files+=("$out/$name.csv")
  done
done
summarise "${files[@]}"
