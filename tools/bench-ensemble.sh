#!/usr/bin/env bash
# Seeds per minute of `springwing ensemble`: the local executor, and SLURM
# with one and with two tasks at a time (the parallel speed-up), each on a
# fresh copy of the project whose seed-independent stages are computed
# first, so only per-seed work is timed. Needs a SLURM cluster answering
# `sinfo` (tools/slurm-up.sh) for the SLURM rows.
#   SEEDS=4 PROFILE=quick SPRINGWING=target/release/springwing tools/bench-ensemble.sh
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS="${SEEDS:-4}"
PROFILE="${PROFILE:-quick}"
if [ -z "${SPRINGWING:-}" ]; then
  cargo build --release --bin springwing >&2
  SPRINGWING="${CARGO_TARGET_DIR:-target}/release/springwing"
fi
SPRINGWING="$(realpath "$SPRINGWING")"

fresh() {
  local dir
  dir="$(mktemp -d)"
  cp pipeline.toml "$dir/"
  cp -r data reports "$dir/"
  rm -rf "$dir/reports/out"
  # the seed-independent stages, once (seed 1 is not in the timed ensemble)
  "$SPRINGWING" --root "$dir" --profile "$PROFILE" -q ensemble --seeds 1 --first-seed 1 >/dev/null 2>&1
  echo "$dir"
}

timed() {
  local dir="$1"; shift
  local start end
  start=$(date +%s.%N)
  "$SPRINGWING" --root "$dir" --profile "$PROFILE" -q ensemble --seeds "$SEEDS" --first-seed 1000 "$@" >/dev/null 2>&1
  end=$(date +%s.%N)
  awk "BEGIN { print $end - $start }"
}

printf '%-26s %8s %8s %12s\n' executor seeds seconds seeds/min
report() { printf '%-26s %8d %8.1f %12.2f\n' "$1" "$SEEDS" "$2" "$(awk "BEGIN { print $SEEDS * 60 / $2 }")"; }
local_s=$(timed "$(fresh)")
report local "$local_s"
if sinfo -h >/dev/null 2>&1; then
  one=$(timed "$(fresh)" --executor slurm --max-tasks 1 --jobs 1)
  report "slurm, 1 task at a time" "$one"
  two=$(timed "$(fresh)" --executor slurm --max-tasks 2 --jobs 1)
  report "slurm, 2 tasks at a time" "$two"
  printf 'speed-up from 1 to 2 workers: %.2f\n' "$(awk "BEGIN { print $one / $two }")"
else
  echo "no SLURM cluster answers sinfo: the SLURM rows are not measured (tools/slurm-up.sh)"
fi
