#!/usr/bin/env bash
# Installs the packages used only by the peer comparisons (tests/peers/, scripts/make-benchmarks-
# report.sh) beyond scripts/install-deps.sh (which already brings numpy and scipy): GNU Octave and
# its signal package (tfestimate). Debian 12 packages; run as root (or with sudo). Safe to run
# twice. Not needed to build or test teletune: without Octave the report skips the Octave row.
set -euo pipefail
PKGS=(
  python3-numpy python3-scipy   # numpy/scipy peers (also in install-deps.sh)
  octave                        # GNU Octave (octave-cli)
  octave-signal                 # tfestimate, pwelch (the Welch transfer-function peer)
)
bash "$(dirname "$0")/apt-install.sh" "${PKGS[@]}"
