# Issue 17, fast start: the lean executable links none of the heavy libraries, lists every command,
# hands the plug-in commands to teletune-commands.so, loads plotting (teletune-plot.so) only to plot,
# and names the missing plug-in (exit 127) when the installation is incomplete.
S=$SRC/data/systems/thesis_sensitivity.json
fail() { echo "FAIL: $*"; exit 1; }

# What the executable itself needs at start-up: no Ceres, glog, NLopt, FFTW, PLplot, cairo, matio,
# HDF5, curl, OpenSSL, KDL, BLAS.
needed=$(readelf -d "$TT" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p')
[ -n "$needed" ] || fail "readelf found no NEEDED entries in $TT"
for heavy in ceres glog gflags nlopt fftw plplot cairo matio hdf5 curl crypto ssl orocos blas lapack cholmod; do
  if echo "$needed" | grep -qi "$heavy"; then fail "the lean executable links $heavy: $(echo $needed)"; fi
done

# Every command is listed by the lean executable's help, the plug-in's among them.
expect_exit 0 "$TT" --help
for c in stability transparency passivity sweep margin tune check-config smc-gains identify synth simulate replay pipeline zwidth; do
  grep -q "^  $c " out.txt || fail "'$c' missing from teletune --help"
done

# A light command loads no plug-in (LD_DEBUG=files logs every object the loader opens) ...
LD_DEBUG=files "$TT" stability --system "$S" --json > st.json 2> ld.txt || fail "stability failed"
grep -q '"w2"' st.json || fail "stability --json: no w2"
if grep -q 'teletune-commands\|teletune-plot\|libplplot' ld.txt; then fail "stability loaded a plug-in"; fi
# ... and to plot it loads the plotting plug-in only.
LD_DEBUG=files "$TT" stability --system "$S" --plot st.png > /dev/null 2> ld.txt || fail "stability --plot failed"
[ -s st.png ] || fail "no st.png"
grep -q 'teletune-plot.so' ld.txt || fail "teletune-plot.so not loaded by --plot"
if grep -q 'teletune-commands' ld.txt; then fail "stability --plot loaded the commands plug-in"; fi
# A plug-in command runs in the plug-in, with its full help and its own "did you mean".
LD_DEBUG=files "$TT" tune --help > tune_help.txt 2> ld.txt || fail "tune --help failed"
grep -q 'teletune-commands.so' ld.txt || fail "tune did not load teletune-commands.so"
grep -q -- '--ks-margin' tune_help.txt || fail "tune --help is not tune's own help"
expect_exit 2 "$TT" identify actuatr
expect_grep "^teletune identify: error: unknown command 'actuatr' (did you mean actuator?)" err.txt
expect_exit 2 "$TT" tuen
expect_grep "^teletune: error: unknown command 'tuen' (did you mean tune?)" err.txt

# The same answers in the plug-in as in the lean executable (the pipeline runs stability there).
"$TT" stability --system "$S" --json > lean.json
expect_exit 0 "$TT" tune --kp 1 --kf 0.3 --delay 0.1 -o t.json -q
expect_exit 0 "$TT" check-config t.json
# Incomplete installation: the missing plug-in's path is named, exit 127, no output left behind.
mkdir empty
TELETUNE_PLUGIN_DIR=$PWD/empty expect_exit 127 "$TT" check-config t.json
expect_grep "teletune check-config: error: this command is in the plug-in $PWD/empty/teletune-commands.so, which cannot be loaded" err.txt
TELETUNE_PLUGIN_DIR=$PWD/empty expect_exit 127 "$TT" stability --system "$S" --curve c.csv --plot p.png
expect_grep "teletune stability: error: plotting needs the plug-in $PWD/empty/teletune-plot.so, which cannot be loaded" err.txt
[ ! -e p.png ] || fail "p.png written without the plotting plug-in"
if ls | grep -q 'tmp-'; then fail "temporary files left: $(ls)"; fi
# The light commands and --version need no plug-in at all.
TELETUNE_PLUGIN_DIR=$PWD/empty expect_exit 0 "$TT" --version
expect_grep '^teletune ' out.txt
TELETUNE_PLUGIN_DIR=$PWD/empty "$TT" stability --system "$S" --json > noplug.json || fail "stability without plug-ins"
cmp -s lean.json noplug.json || fail "stability differs without the plug-in folder"
# Exit 127 is documented.
"$TT" --help | grep -q '^  127 ' || fail "exit code 127 not documented in teletune --help"
echo "fast start: OK"
