# Issue 17: `sweep --shard auto` takes K/N from a Slurm job array (SLURM_ARRAY_TASK_ID, _COUNT,
# _MIN, _MAX, _STEP); the shards of an array concatenate to the unsharded sweep, whatever id the
# array starts at and whatever its step. Without the variables, or for an array that is not a
# range: exit 2 naming the variable.
S=$SRC/data/systems/thesis_sensitivity.json
fail() { echo "FAIL: $*"; exit 1; }
sweep=(sweep --system "$S" --vary bs=1:100:7:log --vary delay=0.01:1:5 -q)   # 35 points
unset SLURM_ARRAY_TASK_ID SLURM_ARRAY_TASK_COUNT SLURM_ARRAY_TASK_MIN SLURM_ARRAY_TASK_MAX SLURM_ARRAY_TASK_STEP
expect_exit 0 "$TT" "${sweep[@]}" -o full.csv
[ "$(wc -l < full.csv)" = 36 ] || fail "full sweep: $(wc -l < full.csv) lines, expected 36"

# run_array MIN MAX STEP: every task of sbatch --array=MIN-MAX:STEP, then the shards concatenated.
run_array() {
  local min=$1 max=$2 step=$3 count=$(( ($2 - $1) / $3 + 1 )) id k=1
  rm -f shard_*.csv
  for (( id = min; id <= max; id += step )); do
    SLURM_ARRAY_TASK_ID=$id SLURM_ARRAY_TASK_COUNT=$count SLURM_ARRAY_TASK_MIN=$min SLURM_ARRAY_TASK_MAX=$max \
      SLURM_ARRAY_TASK_STEP=$step expect_exit 0 "$TT" "${sweep[@]}" --shard auto -o "shard_$(printf %03d $k).csv"
    # the same rows as the explicit --shard K/N
    expect_exit 0 "$TT" "${sweep[@]}" --shard "$k/$count" -o explicit.csv
    cmp -s explicit.csv "shard_$(printf %03d $k).csv" || fail "array $min-$max:$step task $id differs from --shard $k/$count"
    k=$((k + 1))
  done
  cat shard_*.csv > joined.csv
  cmp -s full.csv joined.csv || { diff full.csv joined.csv | head; fail "array $min-$max:$step: shards do not concatenate to the sweep"; }
}
run_array 0 3 1     # sbatch --array=0-3
run_array 1 4 1     # --array=1-4
run_array 7 10 1    # ids need not start at 0 or 1
run_array 0 12 4    # --array=0-12:4: ids 0 4 8 12
run_array 1 35 1    # one point a task
run_array 3 3 1     # a one-task array: the whole sweep

# Not in a job array: exit 2, naming the variable and the alternative.
expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "^teletune sweep: error: --shard auto: SLURM_ARRAY_TASK_ID is not set" err.txt
expect_grep "give --shard K/N" err.txt
SLURM_ARRAY_TASK_ID=2 expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "SLURM_ARRAY_TASK_COUNT is not set" err.txt
SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_COUNT=4 expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "SLURM_ARRAY_TASK_MIN is not set" err.txt
# An array given as a list (--array=1,5,6): not a range.
SLURM_ARRAY_TASK_ID=5 SLURM_ARRAY_TASK_COUNT=3 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_MAX=6 SLURM_ARRAY_TASK_STEP=1 \
  expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "the job array is not a range" err.txt
# A task id outside the array, a malformed variable.
SLURM_ARRAY_TASK_ID=9 SLURM_ARRAY_TASK_COUNT=4 SLURM_ARRAY_TASK_MIN=1 expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "SLURM_ARRAY_TASK_ID=9 is not one of the array's 4 tasks" err.txt
SLURM_ARRAY_TASK_ID=x2 SLURM_ARRAY_TASK_COUNT=4 SLURM_ARRAY_TASK_MIN=1 expect_exit 2 "$TT" "${sweep[@]}" --shard auto -o x.csv
expect_grep "SLURM_ARRAY_TASK_ID='x2' is not a non-negative integer" err.txt
[ ! -e x.csv ] || fail "x.csv written by a refused --shard auto"
# --shard K/N keeps its syntax; trailing characters are refused.
expect_exit 2 "$TT" "${sweep[@]}" --shard 1/2x -o x.csv
expect_grep "expected K/N with 1 <= K <= N, or auto" err.txt
echo "slurm shard: OK"
