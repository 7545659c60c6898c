// libFuzzer target for the scenario loaders (teleoperation scenarios and arm scenarios): any
// bytes must parse or raise teletune::Error, never crash, hang or throw anything else; an
// accepted teleoperation scenario must validate and survive a write/parse round trip. (Nothing
// is simulated: the loader is the attack surface, the simulation's limits are validate()'s.)
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "teletune/core/error.hpp"
#include "teletune/core/json.hpp"
#include "teletune/sim/arm_scenario.hpp"
#include "teletune/sim/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  teletune::Json doc;
  try {
    doc = teletune::parse_json_text(text, "fuzz.json");
  } catch (const teletune::Error&) {
    return 0;
  }
  try {
    if (teletune::sim::is_arm_scenario(doc)) {
      // arm model paths resolve relative to the (nonexistent) file: must fail cleanly
      (void)teletune::sim::arm_scenario_from_json(doc, "/nonexistent/fuzz.json");
      return 0;
    }
    const teletune::sim::TeleopScenario s = teletune::sim::scenario_from_json(doc, "fuzz.json");
    const teletune::Json back = teletune::sim::scenario_to_json(s);
    try {
      (void)teletune::sim::scenario_from_json(teletune::parse_json_text(back.dump(), "rt.json"), "rt.json");
    } catch (const teletune::Error&) {
      std::abort();  // what was accepted must read back
    }
  } catch (const teletune::Error&) {
    return 0;
  }
  return 0;
}
