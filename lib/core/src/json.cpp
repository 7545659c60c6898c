#include "teletune/core/json.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/error.hpp"

namespace teletune {

namespace {

/// 1-based line and column of byte offset `upto` in `text`.
std::pair<std::size_t, std::size_t> line_col(const std::string& text, std::size_t upto) {
  std::size_t line = 1, col = 1;
  upto = std::min(upto, text.size());
  for (std::size_t i = 0; i < upto; ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return {line, col};
}

/// Tracks the JSON path during parsing to reject a key repeated in one object (nlohmann keeps
/// the last one silently: a repeated gain in a tuning file would go unnoticed).
class DuplicateKeyCheck {
 public:
  explicit DuplicateKeyCheck(const std::string& source) : source_(source) {}
  bool operator()(int /*depth*/, nlohmann::json::parse_event_t ev, Json& parsed) {
    using E = nlohmann::json::parse_event_t;
    switch (ev) {
      case E::object_start: frames_.push_back({true, {}, 0, {}}); break;
      case E::array_start: frames_.push_back({false, {}, 0, {}}); break;
      case E::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (std::find(f.keys.begin(), f.keys.end(), f.key) != f.keys.end()) {
          InputLocation loc(source_);
          loc.json_path = path();
          throw InputError(loc, fmt::format("duplicated key '{}' (each key may appear once in an object)", f.key));
        }
        f.keys.push_back(f.key);
        break;
      }
      case E::object_end:
      case E::array_end:
        frames_.pop_back();
        [[fallthrough]];
      case E::value:
        if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
        break;
    }
    return true;
  }

 private:
  struct Frame {
    bool object;
    std::string key;          // current key (objects)
    std::size_t index;        // current element (arrays)
    std::vector<std::string> keys;
  };
  std::string path() const {
    std::string p;
    for (const Frame& f : frames_) {
      p += '/';
      if (!f.object) {
        p += std::to_string(f.index);
        continue;
      }
      for (char c : f.key) p += c == '~' ? std::string("~0") : c == '/' ? std::string("~1") : std::string(1, c);
    }
    return p;
  }
  const std::string& source_;
  std::vector<Frame> frames_;
};

}  // namespace

Json parse_json_text(const std::string& text, const std::string& source) {
  try {
    return Json::parse(text, DuplicateKeyCheck(source));
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based offset of the error; turn it into line/column.
    auto [line, col] = line_col(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string msg = e.what();
    auto p = msg.find("parse error");
    if (p != std::string::npos) msg = msg.substr(p);
    throw InputError({source, line, col}, fmt::format("invalid JSON: {}", msg));
  } catch (const nlohmann::json::out_of_range& e) {
    // "number overflow parsing '1e400'": no position in the exception; locate the literal.
    std::string msg = e.what();
    std::size_t line = 0, col = 0;
    const auto q = msg.find('\'');
    const auto q2 = q == std::string::npos ? q : msg.find('\'', q + 1);
    if (q2 != std::string::npos) {
      const auto at = text.find(msg.substr(q + 1, q2 - q - 1));
      if (at != std::string::npos) std::tie(line, col) = line_col(text, at);
    }
    auto p = msg.find(']');
    if (p != std::string::npos) msg = msg.substr(p + 2);
    throw InputError({source, line, col}, fmt::format("invalid JSON: {} (beyond the double range)", msg));
  }
}

Json parse_json_file(const std::string& path) { return parse_json_text(read_text_file(path), path); }

Json json_number(double v) {
  if (!std::isfinite(v)) return nullptr;
  return v;
}

double json_number_or_inf(const Json& j) {
  if (j.is_null()) return std::numeric_limits<double>::infinity();
  return j.get<double>();
}

namespace {
const char* type_name(const Json& j) {
  if (j.is_null()) return "null";
  if (j.is_boolean()) return "a boolean";
  if (j.is_number()) return "a number";
  if (j.is_string()) return "a string";
  if (j.is_array()) return "an array";
  return "an object";
}
}  // namespace

void JsonView::fail(const std::string& what, const std::string& key) const {
  InputLocation loc;
  loc.file = file_;
  loc.json_path = key.empty() ? (path_.empty() ? "/" : path_) : child(key);
  throw InputError(loc, what);
}

void JsonView::expect_object() const {
  if (!j_->is_object()) fail(fmt::format("expected an object, got {}", type_name(*j_)));
}

bool JsonView::has(const std::string& key) const { return j_->is_object() && j_->contains(key); }

JsonView JsonView::at(const std::string& key) const {
  expect_object();
  if (!j_->contains(key)) fail("missing required key", key);
  return JsonView((*j_)[key], file_, child(key));
}

JsonView JsonView::at(std::size_t index) const {
  if (!j_->is_array()) fail(fmt::format("expected an array, got {}", type_name(*j_)));
  if (index >= j_->size()) fail(fmt::format("index {} out of range", index));
  return JsonView((*j_)[index], file_, path_ + "/" + std::to_string(index));
}

std::size_t JsonView::size() const {
  if (!j_->is_array()) fail(fmt::format("expected an array, got {}", type_name(*j_)));
  return j_->size();
}

double JsonView::number(const std::string& key) const {
  JsonView v = at(key);
  if (!v.j_->is_number()) fail(fmt::format("expected a number, got {}", type_name(*v.j_)), key);
  double x = v.j_->get<double>();
  if (!std::isfinite(x)) fail("expected a finite number", key);
  return x;
}

std::optional<double> JsonView::optional_number(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return number(key);
}

double JsonView::number_or(const std::string& key, double def) const {
  return has(key) ? number(key) : def;
}

double JsonView::number_or_inf(const std::string& key, double def) const {
  if (!has(key)) return def;
  if (j_->at(key).is_null()) return std::numeric_limits<double>::infinity();
  return number(key);
}

std::string JsonView::string(const std::string& key) const {
  JsonView v = at(key);
  if (!v.j_->is_string()) fail(fmt::format("expected a string, got {}", type_name(*v.j_)), key);
  return v.j_->get<std::string>();
}

int JsonView::integer(const std::string& key) const {
  JsonView v = at(key);
  if (!v.j_->is_number_integer())
    fail(fmt::format("expected an integer, got {}", type_name(*v.j_)), key);
  return v.j_->get<int>();
}

bool JsonView::boolean(const std::string& key) const {
  JsonView v = at(key);
  if (!v.j_->is_boolean()) fail(fmt::format("expected true or false, got {}", type_name(*v.j_)), key);
  return v.j_->get<bool>();
}

std::vector<double> JsonView::numbers(const std::string& key) const {
  JsonView v = at(key);
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Json& e = (*v.j_)[i];
    if (!e.is_number() || !std::isfinite(e.get<double>()))
      v.fail(fmt::format("element {}: expected a finite number, got {}", i, type_name(e)));
    out.push_back(e.get<double>());
  }
  return out;
}

void JsonView::only_keys(const std::vector<std::string>& allowed) const {
  expect_object();
  for (auto it = j_->begin(); it != j_->end(); ++it) {
    bool ok = false;
    for (const auto& a : allowed) ok = ok || a == it.key();
    if (!ok) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(fmt::format("unknown key (allowed: {})", list), it.key());
    }
  }
}

}  // namespace teletune
