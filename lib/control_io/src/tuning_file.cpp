#include "teletune/control_io/tuning_file.hpp"

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/provenance.hpp"
#include "teletune/core/version.hpp"

namespace teletune::tuning_file {

Json make_provenance(const std::string& command_line, const std::vector<std::string>& inputs) {
  Json p;
  p["tool"] = "teletune";
  p["version"] = kVersion;
  p["git_revision"] = kGitRevision;
  p["command_line"] = command_line;
  Json ins = Json::array();
  for (const auto& in : inputs) {
    if (in.empty()) continue;
    ins.push_back(Json{{"path", in}, {"sha256", sha256_file(in)}});
  }
  p["inputs"] = ins;
  p["utc_time"] = utc_timestamp();
  return p;
}

void check_format(const Json& doc, const std::string& file) {
  JsonView v(doc, file);
  v.expect_object();
  if (!v.has("format"))
    v.fail(fmt::format("missing required key: not a teletune tuning file (expected \"format\": \"{}\")",
                       kFormatName), "format");
  if (v.string("format") != kFormatName)
    v.fail(fmt::format("expected \"{}\", got \"{}\"", kFormatName, v.string("format")), "format");
  int ver = v.integer("version");
  if (ver != kFormatVersion)
    v.fail(fmt::format("unsupported version {} (this teletune reads version {})", ver, kFormatVersion),
           "version");
}

void add_section(const std::string& in_path, const std::string& out_path, const std::string& section,
                 const Json& value, const std::string& command_line,
                 const std::vector<std::string>& extra_inputs) {
  refuse_overwrite_of_inputs(out_path, {in_path}, "-o");
  Json doc = parse_json_file(in_path);
  check_format(doc, in_path);
  Json prov = make_provenance(command_line, [&] {
    std::vector<std::string> all{in_path};
    all.insert(all.end(), extra_inputs.begin(), extra_inputs.end());
    return all;
  }());
  Json history = Json::array();
  if (doc.contains("provenance") && doc["provenance"].is_object()) {
    Json old = doc["provenance"];
    if (old.contains("history") && old["history"].is_array()) history = old["history"];
    old.erase("history");
    history.push_back(old);
  }
  prov["history"] = history;
  doc["provenance"] = prov;
  doc[section] = value;
  std::vector<std::string> inputs{in_path};
  inputs.insert(inputs.end(), extra_inputs.begin(), extra_inputs.end());
  write_file_atomically(out_path, doc.dump(2) + "\n", inputs);
}

void write_standalone(const std::string& out_path, Json doc, const std::string& command_line,
                      const std::vector<std::string>& inputs) {
  doc["provenance"] = make_provenance(command_line, inputs);
  write_file_atomically(out_path, doc.dump(2) + "\n", inputs);
}

}  // namespace teletune::tuning_file
