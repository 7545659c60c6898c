// libFuzzer target for the tuning-file loader (JSON parse with line/column and duplicate-key
// errors, schema with JSON-path errors): any bytes must load or raise teletune::Error, never
// crash, hang or throw anything else; a loaded file must survive a write/load round trip.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "teletune/control_io/tuning.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  namespace tf = teletune::tuning_file;
  tf::Tuning t;
  try {
    t = tf::tuning_from_json(teletune::parse_json_text(text, "fuzz.json"), "fuzz.json");
  } catch (const teletune::Error&) {
    return 0;
  }
  // Round trip: what was accepted is written and read back without error.
  try {
    const teletune::Json doc = tf::tuning_to_json(t);
    (void)tf::tuning_from_json(teletune::parse_json_text(doc.dump(), "roundtrip.json"), "roundtrip.json");
  } catch (const teletune::Error&) {
    std::abort();
  }
  return 0;
}
