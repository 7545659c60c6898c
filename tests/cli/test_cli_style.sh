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
