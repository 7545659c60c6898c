# One CLI style: every error is "teletune <command>: error: ..." (exit 2 for the command line),
# unknown options and commands get a "did you mean" from the command's own names, and output
# files are -o/--out everywhere (old long names warn).
S=$SRC/data/systems/thesis_sensitivity.json

# did-you-mean, from the command's own options (sweep has --threads, stability has --system)
expect_exit 2 "$TT" stability --sytem "$S"
expect_grep "^teletune stability: error: unknown option '--sytem' (did you mean --system?)" err.txt
expect_exit 2 "$TT" sweep --system "$S" --vary bs=1:2:2 --treads=2
expect_grep "^teletune sweep: error: unknown option '--treads' (did you mean --threads?)" err.txt
expect_exit 2 "$TT" margin --system "$S" --bnd 3
expect_grep "did you mean --band?" err.txt
# nothing close: no suggestion
expect_exit 2 "$TT" stability --zzzzzzzz
expect_grep "unknown option '--zzzzzzzz'$" err.txt
# commands and subcommands
expect_exit 2 "$TT" stabilty --system "$S"
expect_grep "^teletune: error: unknown command 'stabilty' (did you mean stability?)" err.txt
expect_exit 2 "$TT" identify actuatr
expect_grep "^teletune identify: error: unknown command 'actuatr' (did you mean actuator?)" err.txt
# a misspelt required option is named as the cause
expect_exit 2 "$TT" identify actuator --lgo x.csv
expect_grep "^teletune identify actuator: error: unknown option '--lgo' (did you mean --log?)" err.txt
# one prefix for parse errors, bad values and run-time usage errors alike
expect_exit 2 "$TT" stability --bm abc
expect_grep '^teletune stability: error: ' err.txt
expect_exit 2 "$TT" stability --system "$S" --delay -1
expect_grep '^teletune stability: error: ' err.txt
expect_exit 2 "$TT" sweep --system "$S" --threads 0 --vary bs=1:2:2
expect_grep '^teletune sweep: error: ' err.txt
expect_exit 2 "$TT"
expect_grep '^teletune: error: a command is required' err.txt

# -o/--out in every command; --output is a deprecated alias with a warning, same file content
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:10:3 -q --out new.csv
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:10:3 -q --output old.csv
expect_grep '^teletune sweep: warning: --output is deprecated, use -o/--out' err.txt
cmp new.csv old.csv
expect_exit 0 "$TT" sweep --system "$S" --vary bs=1:10:3 -q -o short.csv
cmp new.csv short.csv
if grep -q 'deprecated' err.txt; then echo "FAIL: -o warned"; exit 1; fi
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 --out t.json -q
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 --ks-margin 0.9 --output t_old.json -q
expect_grep '^teletune tune: warning: --output is deprecated' err.txt
grep -q '"kp"' t.json || { echo "FAIL: no kp in t.json"; exit 1; }
cmp <(grep '"kp"\|"kf"\|"ks"\|"bs"' t.json) <(grep '"kp"\|"kf"\|"ks"\|"bs"' t_old.json) \
  || { echo "FAIL: tune --output and --out wrote different files"; diff t.json t_old.json | head; exit 1; }
smc=(--m-hat 1.2 --b-hat 2.6 --zeta-min 0.8 --zeta-max 1.25 --disturbance 1 --slave-law super_twisting --rho-rate 5 -q)
expect_exit 0 "$TT" smc-gains --tuning t.json --out s.json "${smc[@]}"
expect_exit 0 "$TT" smc-gains --tuning t.json --output s_old.json "${smc[@]}"
expect_grep '^teletune smc-gains: warning: --output is deprecated' err.txt
[ -s s_old.json ]
# smc-gains still requires its output, given by either name
expect_exit 2 "$TT" smc-gains --tuning t.json "${smc[@]}"
expect_grep '^teletune smc-gains: error: .*-o/--out' err.txt
# the alias is accepted (hidden) by every command that had it
for c in simulate replay pipeline; do
  "$TT" $c --help > h.txt
  expect_grep '\-o,--out' h.txt
done

# identify actuator: the column options are --input-col/--output-col; --input/--output stay one
# release as deprecated (hidden) aliases that warn and give the same result; both names at once,
# or neither, is a command-line error
A=$SRC/data/actuator/f1_joint1.csv
expect_exit 0 "$TT" identify actuator --log "$A" --input-col tau_fw --output-col tau --holdout 0 --max-delay 2 --json
mv out.txt act_new.json
if grep -q 'deprecated' err.txt; then echo "FAIL: --input-col warned"; exit 1; fi
expect_exit 0 "$TT" identify actuator --log "$A" --input tau_fw --output tau --holdout 0 --max-delay 2 --json
expect_grep '^teletune identify actuator: warning: --input is deprecated, use --input-col' err.txt
expect_grep '^teletune identify actuator: warning: --output is deprecated, use --output-col' err.txt
cmp act_new.json out.txt || { echo "FAIL: --input/--output and --input-col/--output-col differ"; exit 1; }
expect_exit 2 "$TT" identify actuator --log "$A" --input-col tau_fw --input tau_fw --output-col tau
expect_grep '^teletune identify actuator: error: .*--input-col only' err.txt
expect_exit 2 "$TT" identify actuator --log "$A" --output-col tau
expect_grep '^teletune identify actuator: error: .*--input-col' err.txt
"$TT" identify actuator --help > h.txt
expect_grep '\-\-input-col' h.txt
if grep -q -- '--input TEXT' h.txt; then echo "FAIL: the deprecated --input is listed in --help"; exit 1; fi
