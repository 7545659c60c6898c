#!/usr/bin/env bash
# Large-log check of the streaming CSV reader through `teletune identify actuator`:
# generates a ROWS x 30 CSV (default 1e7 rows, ~2.8 GB: time, tau_fw, tau = a first-order filter
# of tau_fw delayed one sample, and 27 noise columns) in /tmp, runs the identification under
# /usr/bin/time -v and reports wall time, MB/s of log and peak RSS (max resident set size).
#
# Usage: tests/peers/large_log.sh [TELETUNE_BINARY] [ROWS]
#   MODE=spectrum (default: read + Welch only, so the time is mostly the reader's) or MODE=full
#   (dead-time search and the Ceres fits on all ROWS samples too: much slower).
#   KEEP=1 keeps the generated file (it is reused when it exists with the same row count).
# Skips (exit 0, "SKIP") when /tmp has less than 8 GB free.
set -euo pipefail
TT=${1:-teletune}
ROWS=${2:-10000000}
MODE=${MODE:-spectrum}
F=/tmp/teletune_large_log_${ROWS}.csv

avail_kb=$(df -Pk /tmp | awk 'NR == 2 {print $4}')
if [ "$avail_kb" -lt $((8 * 1024 * 1024)) ] && [ ! -s "$F" ]; then
  echo "SKIP: /tmp has $((avail_kb / 1024 / 1024)) GB free, 8 GB needed"
  df -h /tmp
  exit 0
fi

if [ ! -s "$F" ]; then
  echo "generating $F ($ROWS rows x 30 columns)..." >&2
  t0=$(date +%s.%N)
  awk -v rows="$ROWS" 'BEGIN {
    srand(1); a = 0.75; y = 0; u0 = 0
    h = "time,tau_fw,tau"; for (c = 3; c < 30; c++) h = h ",s" c; print h
    for (k = 0; k < rows; k++) {
      u = rand() * 2 - 1; y = a * y + (1 - a) * u0; u0 = u
      line = sprintf("%.3f,%.6f,%.6f", k * 0.001, u, y + 0.001 * (rand() - 0.5))
      for (c = 3; c < 30; c++) line = line sprintf(",%.6f", rand() * 2 - 1)
      print line
    }
  }' > "$F.part"
  mv "$F.part" "$F"
  t1=$(date +%s.%N)
  echo "generated in $(echo "$t1 - $t0" | bc) s" >&2
fi
trap '[ "${KEEP:-0}" = 1 ] || rm -f "$F" "$F.part"' EXIT

bytes=$(stat -c %s "$F")
args=(identify actuator --log "$F" --input-col tau_fw --output-col tau --segment 4096)
[ "$MODE" = spectrum ] && args+=(--spectrum-only)
echo "running: $TT ${args[*]}" >&2
/usr/bin/time -v "$TT" "${args[@]}" > /tmp/teletune_large_log.out 2> /tmp/teletune_large_log.time || {
  echo "FAIL: teletune exited with $?"; tail -30 /tmp/teletune_large_log.time; exit 1; }
grep '^teletune' /tmp/teletune_large_log.time >&2 || true
wall=$(awk -F': ' '/Elapsed \(wall clock\)/ {n = split($2, p, ":"); s = 0; for (i = 1; i <= n; i++) s = s * 60 + p[i]; print s}' /tmp/teletune_large_log.time)
user=$(awk -F': ' '/User time/ {print $2}' /tmp/teletune_large_log.time)
sys=$(awk -F': ' '/System time/ {print $2}' /tmp/teletune_large_log.time)
rss=$(awk -F': ' '/Maximum resident set size/ {print $2}' /tmp/teletune_large_log.time)
head -3 /tmp/teletune_large_log.out
echo "file:       $F, $ROWS rows x 30 columns, $(echo "scale=1; $bytes / 1000000" | bc) MB"
echo "mode:       $MODE"
echo "wall time:  $wall s (user $user s, system $sys s), load average $(cut -d' ' -f1-3 /proc/loadavg)"
echo "throughput: $(echo "scale=0; $bytes / 1000000 / $wall" | bc) MB/s of log, wall clock;" \
     "$(echo "scale=0; $bytes / 1000000 / ($user + $sys)" | bc) MB/s per CPU second"
echo "peak RSS:   $(echo "scale=0; $rss / 1024" | bc) MB ($(echo "scale=1; 100 * $rss * 1024 / $bytes" | bc) % of the file size)"
