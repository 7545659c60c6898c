#pragma once
// The teletune tuning file: one self-describing JSON document that the runtime controllers load.
//
// Top level (SI units: kg, N s/m, N/m, s, rad/s, N, J):
//   "format": "teletune-tuning", "version": 1,
//   "provenance": { tool, version, git_revision, command_line, inputs: [{path, sha256}], utc_time,
//                   history: [ earlier provenance records of the steps that extended the file ] },
//   "sample_time", "design_delay", "kp", "kf",
//   "master": {mm, bm, km}, "profiles": {"L": {ms, bs, ks}, "H": {ms, bs, ks, scale}},
//   "switching": {...}, "adaptation": {...},
//   "actuator": {...}   (identify actuator; dead time in controller samples at "sample_time",
//                        docs/tuning-file.md), "friction": {...} (identify friction),
//   "smc": {...}        (controller gains)
// Sections written by later steps are added with add_section(); the loader (tuning.hpp) reads
// the whole file into typed structs and refuses one whose profile L is not absolutely stable at
// d + T (stability_check.hpp).
#include <string>
#include <vector>

#include "teletune/core/json.hpp"

namespace teletune::tuning_file {

inline constexpr const char* kFormatName = "teletune-tuning";
inline constexpr int kFormatVersion = 1;

/// A provenance record for a file written now by `command_line` from `inputs`.
Json make_provenance(const std::string& command_line, const std::vector<std::string>& inputs);

/// Reads `in_path`, checks it is a teletune tuning file (format name and version; InputError
/// naming the JSON path otherwise), sets top-level key `section` to `value` (replacing an older
/// one), pushes the previous provenance onto provenance.history, records the new provenance and
/// writes `out_path` atomically. UsageError if out_path is the same file as in_path.
void add_section(const std::string& in_path, const std::string& out_path, const std::string& section,
                 const Json& value, const std::string& command_line,
                 const std::vector<std::string>& extra_inputs = {});

/// Writes a standalone JSON document (e.g. a model file) atomically, with provenance added under
/// "provenance". Refuses to overwrite any of `inputs`.
void write_standalone(const std::string& out_path, Json doc, const std::string& command_line,
                      const std::vector<std::string>& inputs);

/// Checks the format name and version of a parsed tuning file (InputError otherwise).
void check_format(const Json& doc, const std::string& file);

}  // namespace teletune::tuning_file
