#!/bin/sh
# A sweep a CI job runs on every change of a machine's config, gating on its exit code.
#
#   0  every point designed, passed its checks: gates  -> the job passes
#   1  some point failed a design or a gate              -> the job fails
#   2  bad input (the config, the grid, a point's values) -> the job fails
#
# The gates are the config's checks: section, here given on the command line. The
# sweep resumes if the job is restarted on the same workspace (finished points are
# skipped), and sweep.csv / sweep.jsonl / pareto.png are the artifacts to keep.
#
# Usage: examples/ci-sweep.sh [CONFIG] [OUT]   (from the repository's root)
set -u

CONFIG=${1:-configs/houlston_example1.yaml}
OUT=${2:-out/ci-sweep}
AMBCTL=${AMBCTL:-ambctl}

mkdir -p "$(dirname "$OUT")"
$AMBCTL sweep "$CONFIG" \
    --grid 'weights.S=logspace(0,2,5)' \
    --grid 'weights.R=[0.1,1]' \
    --set checks.min_damping_ratio=0.02 \
    --until simulate \
    --out "$OUT" \
    --json > "$OUT.summary.json"
status=$?

case $status in
    0) echo "ci-sweep: every point passed (see $OUT/sweep.csv)" ;;
    1) echo "ci-sweep: some points failed their design or checks: (see $OUT/sweep.csv)" >&2 ;;
    2) echo "ci-sweep: bad input (see $OUT.summary.json)" >&2 ;;
    *) echo "ci-sweep: ambctl sweep ended with exit code $status" >&2 ;;
esac
exit $status
