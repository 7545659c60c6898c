// matio opened on first use (issue 17, fast start): libmatio brings HDF5, curl and Kerberos, about
// 20 libraries that a program reading or writing no .mat file (the CLI's network commands) should
// not load. Internal to lib/core (mat_log.cpp reads logs, frd.cpp writes frequency responses).
#pragma once

#include <matio.h>

namespace teletune::detail {

#define TELETUNE_MATIO_FUNCTIONS(X)                                                                      \
  X(LogInitFunc) X(Close) X(VarFree) X(VarGetCell) X(VarGetStructFieldByName) X(VarGetStructFieldnames) \
  X(VarGetNumberOfFields) X(Open) X(VarReadNext) X(CreateVer) X(VarCreate) X(VarWrite)

struct Matio {
#define TELETUNE_MATIO_FN(f) decltype(&::Mat_##f) f = nullptr;
  TELETUNE_MATIO_FUNCTIONS(TELETUNE_MATIO_FN)
#undef TELETUNE_MATIO_FN
};

/// The matio functions, resolved on the first call; throws Error with exit code 127 (the CLI's
/// "incomplete installation") naming the library when it cannot be loaded.
const Matio& matio();

}  // namespace teletune::detail
