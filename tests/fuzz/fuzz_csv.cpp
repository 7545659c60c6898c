// libFuzzer target for the streaming CSV reader: any bytes must either parse or raise
// teletune::Error (InputError), never crash, hang or read out of bounds; a parsed table must be
// rectangular with one line number per row. The input goes to a per-process temporary file
// because the reader reads files (chunked read(2), as for real logs).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"

namespace {
const std::string& temp_path() {
  static const std::string p = "/tmp/teletune_fuzz_csv_" + std::to_string(::getpid()) + ".csv";
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  {
    std::FILE* f = std::fopen(temp_path().c_str(), "wb");
    if (!f) return 0;
    if (size) std::fwrite(data, 1, size, f);
    std::fclose(f);
  }
  // First byte chooses the options (delimiter, non-finite), the rest is the file.
  teletune::CsvReadOptions o;
  if (size > 0) {
    const unsigned char c = data[0];
    o.delimiter = "\0,;\t"[c & 3];
    o.allow_nonfinite = (c & 4) != 0;
  }
  try {
    teletune::CsvReader r(temp_path(), o);
    std::vector<std::string> names;
    for (std::size_t k = 0; k < r.header().size() && k < 8; k += 1 + (size % 3)) names.push_back(r.header()[k]);
    if (!r.header().empty()) names.push_back(r.header().front());  // a name asked twice
    teletune::CsvTable t = r.read(names);
    for (const auto& c : t.columns)
      if (c.size() != t.rows()) std::abort();
    if (t.line_of_row.size() != t.rows()) std::abort();
    if (!o.allow_nonfinite)
      for (const auto& c : t.columns)
        for (double v : c)
          if (!std::isfinite(v)) std::abort();
  } catch (const teletune::Error&) {
  }
  std::remove(temp_path().c_str());
  return 0;
}
