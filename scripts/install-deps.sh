#!/usr/bin/env bash
# Installs everything teletune needs to build, test and make its reports, from Debian 12 packages.
# Run as root (or with sudo). Safe to run twice.
set -euo pipefail
PKGS=(
  cmake g++ make pkg-config git ca-certificates
  libeigen3-dev            # linear algebra (runtime controllers depend on it only)
  libnlopt-cxx-dev         # constrained global/local optimisation (tuning)
  libceres-dev             # nonlinear least squares with covariance (identification)
  libcli11-dev             # command-line parsing
  libfmt-dev               # formatting
  nlohmann-json3-dev       # JSON tuning files, system files, scenarios
  libboost-dev             # Boost.Math TOMS 748 root bracketing
  libfftw3-dev             # FFT for Welch spectral estimates
  libplplot-dev plplot-driver-cairo  # PNG/SVG plots
  libssl-dev               # SHA-256 of inputs (provenance)
  libmatio-dev             # MATLAB .mat logs (MAT5 and 7.3/HDF5)
  liborocos-kdl-dev        # rigid-body dynamics of the generic N-DOF serial arm (simulate)
  libgtest-dev libbenchmark-dev      # tests and benchmarks
  python3-numpy python3-scipy        # peer comparisons (tests/peers, /usr/bin/python3)
  pybind11-dev python3-dev python3-pytest  # the Python module (python/) and its tests (tests/python)
  python3-distributed                # Dask: teletune.sweep(client=...) and its LocalCluster test
)
bash "$(dirname "$0")/apt-install.sh" "${PKGS[@]}"
