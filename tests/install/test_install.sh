#!/usr/bin/env bash
# Issue 17: `cmake --install` into a temporary prefix, then an out-of-tree consumer (the in-tree
# examples/01 source) configured with find_package(teletune CONFIG COMPONENTS control control_io), built,
# and run on data/replay/tuning.json with an "smc" section written by the installed CLI; its output
# must equal the in-tree example's. Also: COMPONENTS control alone loads only Eigen; the pkg-config
# files link the same object.
# Usage: test_install.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
P=$work/prefix
cmake --install "$build" --prefix "$P" > "$work/install.log"
fail() { echo "FAIL: $*"; exit 1; }
[ -x "$P/bin/teletune" ] || fail "no bin/teletune installed"
# (outputs go to files first: `cmd | grep -q` under pipefail fails when grep closes the pipe early)
"$P/bin/teletune" --version > "$work/version.txt" && grep -q "teletune" "$work/version.txt" || fail "installed teletune --version"
# The plug-ins (the commands, plotting) are found relative to the installed executable.
[ -f "$P/lib/teletune/teletune-commands.so" ] || ls "$P"/lib*/teletune/teletune-commands.so > /dev/null \
  || fail "no teletune-commands.so installed"
"$P/bin/teletune" tune --help > "$work/tune-help.txt" && grep -q -- "--ks-margin" "$work/tune-help.txt" \
  || fail "installed teletune tune (the plug-in)"
"$P/bin/teletune" stability --bm 4 --ms 1 --bs 10 --ks 20 --kp 1 --kf 0.3 --delay 0.1 --plot "$work/st.png" > /dev/null \
  && [ -s "$work/st.png" ] || fail "installed teletune stability --plot (the plotting plug-in)"
for lib in control control_io core network; do
  [ -f "$P/include/teletune/$lib/$(ls "$src/lib/$lib/include/teletune/$lib" | head -n1)" ] \
    || fail "headers of $lib not installed"
done
[ -f "$P/include/teletune/core/version.hpp" ] || fail "generated version.hpp not installed"
cfgdir=$(dirname "$(find "$P" -name teletuneConfig.cmake | head -n1)")
[ -f "$cfgdir/teletune-control-targets.cmake" ] || fail "no CMake package under $P"

# COMPONENTS control: Eigen only.
cmake -S "$src/tests/install/consumer" -B "$work/c0" -DCMAKE_PREFIX_PATH="$P" \
  -DTELETUNE_CONSUMER_ONLY_CONTROL=ON > "$work/c0.log" 2>&1 || { cat "$work/c0.log"; fail "control-only configure"; }
grep -q "teletune::control alone: OK" "$work/c0.log" || fail "control-only check did not run"

# The consumer (no optimisation: the point is that it builds and links, not its speed).
cmake -S "$src/tests/install/consumer" -B "$work/c" -DCMAKE_PREFIX_PATH="$P" -DCMAKE_BUILD_TYPE= \
  -DTELETUNE_EXAMPLE_SOURCE="$src/examples/01_load_and_step.cpp" \
  > "$work/c.log" 2>&1 || { cat "$work/c.log"; fail "consumer configure"; }
cmake --build "$work/c" > "$work/cb.log" 2>&1 || { cat "$work/cb.log"; fail "consumer build"; }

cd "$work"
"$P/bin/teletune" smc-gains --tuning "$src/data/replay/tuning.json" -o smc.json --m-hat 1.2 --b-hat 2.6 -q > /dev/null
"$work/c/load_and_step" smc.json > consumer.out 2> consumer.err || { cat consumer.err; fail "consumer run"; }
grep -q "master law saturation" consumer.out || { cat consumer.out; fail "consumer output"; }
"$build/bin/example_01_load_and_step" smc.json > intree.out 2> /dev/null
cmp -s consumer.out intree.out || { diff consumer.out intree.out | head; fail "consumer and in-tree example differ"; }

# pkg-config: the same object links with the .pc files' flags (static libraries: --static).
export PKG_CONFIG_PATH=$(dirname "$(find "$P" -name teletune-control_io.pc | head -n1)")
inc=$(pkg-config --cflags-only-I teletune-control | awk '{ print $1 }')
[ "$(realpath "${inc#-I}")" = "$(realpath "$P/include")" ] || fail "pkg-config --cflags teletune-control: $inc"
obj=$(find "$work/c" -name '01_load_and_step.cpp.o' | head -n1)
# shellcheck disable=SC2046
c++ "$obj" -o pc_load_and_step $(pkg-config --static --libs teletune-control_io) || fail "link with pkg-config"
./pc_load_and_step smc.json > pc.out 2> /dev/null
cmp -s consumer.out pc.out || fail "pkg-config-linked consumer differs"
echo "install + consumer: OK ($(wc -l < consumer.out) lines of output)"
