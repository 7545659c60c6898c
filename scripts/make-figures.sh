#!/usr/bin/env bash
# Regenerates docs/figures/*.png, one plot of each kind shown in the README ("Plots"), by running
# the CLI's --plot on the example data. Deterministic: the same build gives the same figures.
# Usage: scripts/make-figures.sh BUILD_DIR
#   BUILD_DIR: a configured and built teletune tree (BUILD_DIR/bin/teletune).
set -euo pipefail
if [ $# -ne 1 ]; then echo "usage: $0 BUILD_DIR" >&2; exit 2; fi
tt="$(cd "$1" && pwd)/bin/teletune"
[ -x "$tt" ] || { echo "$0: $tt not found (build the 'teletune' target first)" >&2; exit 2; }
root=$(cd "$(dirname "$0")/.." && pwd)
figs="$root/docs/figures"
mkdir -p "$figs"
cd "$root"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Runs a command whose only wanted output is its --plot; exit 4 (a negative verdict) is a result.
run() {
  local rc=0
  "$@" >"$tmp/out" 2>"$tmp/err" || rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 4 ]; then
    echo "$0: failed (exit $rc): $*" >&2
    cat "$tmp/err" >&2
    exit 1
  fi
}
S=data/systems/thesis_sensitivity.json
run "$tt" identify actuator --log data/actuator/f2_joint1.csv --input tau_fw --output tau \
  --validate data/actuator/f2_joint1_validation.csv --plot "$figs/bode.png"
run "$tt" identify actuator --log data/actuator/f2_joint1.csv --input tau_fw --output tau \
  --validate data/actuator/f2_joint1_validation.csv --hz --plot "$tmp/bode_hz.png"
run "$tt" stability --system "$S" --plot "$figs/llewellyn.png"
run "$tt" transparency --system "$S" --be 100 --ke 6e5 --plot "$figs/transparency.png"
run "$tt" margin --system "$S" --band 5 --plot "$figs/margin.png"
run "$tt" sweep --system "$S" --vary bs=1:100:40:log --vary delay=0.01:1:30 --plot "$figs/sweep.png"
run "$tt" zwidth --mass 0.1 --damping 1 --sample-time 0.001 --plot "$figs/zwidth.png"
run "$tt" identify friction --log data/friction/torque_j7.csv --inertia 0.01 \
  --elastic-log data/friction/sweep_j7.csv --validate data/friction/spline_j7.csv --plot "$figs/friction.png"
run "$tt" simulate wall-contact --plot "$figs/simulate.png"
run "$tt" simulate data/scenarios/arm7_smc.json --duration-scale 0.5 --plot "$figs/simulate_arm.png"
run "$tt" replay --log data/replay/teleop_log.csv --tuning data/replay/tuning.json --profile H \
  --slave-mass 1.2 --slave-damping 2.6 --plot "$figs/replay.png"
ls -1 "$figs"
