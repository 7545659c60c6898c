#include "matio_lazy.hpp"

#include <string>

#include <dlfcn.h>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune::detail {

// TELETUNE_MATIO_SONAME is the SONAME of the libmatio found at configure time (lib/core/CMakeLists.txt).
const Matio& matio() {
  static const Matio m = [] {
    Matio t;
    void* h = ::dlopen(TELETUNE_MATIO_SONAME, RTLD_NOW | RTLD_GLOBAL);
    const char* why = h ? nullptr : ::dlerror();
    auto sym = [&](const char* name) {
      void* p = h ? ::dlsym(h, name) : nullptr;
      if (!p)
        throw Error(static_cast<ExitCode>(127),  // the CLI's "incomplete installation"
                    fmt::format("reading or writing a .mat file needs the matio library {}, which cannot be loaded "
                                "({}); install libmatio (Debian: libmatio11)",
                                TELETUNE_MATIO_SONAME, why ? std::string(why) : fmt::format("no {} in it", name)));
      return p;
    };
#define TELETUNE_MATIO_FN(f) t.f = reinterpret_cast<decltype(t.f)>(sym("Mat_" #f));
    TELETUNE_MATIO_FUNCTIONS(TELETUNE_MATIO_FN)
#undef TELETUNE_MATIO_FN
    return t;
  }();
  return m;
}

}  // namespace teletune::detail
