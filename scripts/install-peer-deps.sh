#!/usr/bin/env bash
# Installs the packages used only by the peer comparisons (tests/peers/, scripts/make-benchmarks-
# report.sh) beyond scripts/install-deps.sh (which already brings numpy and scipy): GNU Octave and
# its signal package (tfestimate). Debian 12 packages; run as root (or with sudo). Safe to run
# twice. Not needed to build or test teletune: without Octave the report skips the Octave row.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
PKGS=(
  python3-numpy python3-scipy   # numpy/scipy peers (also in install-deps.sh)
  octave                        # GNU Octave (octave-cli)
  octave-signal                 # tfestimate, pwelch (the Welch transfer-function peer)
)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
