#pragma once
// JSON helpers: parsing files with line/column errors, typed access with JSON-path errors,
// and numbers where an infinite value is written as null.
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace teletune {

using Json = nlohmann::ordered_json;

/// Parses a JSON file; a syntax error becomes an InputError with line and column.
Json parse_json_file(const std::string& path);
/// Parses JSON text; `source` names it in errors.
Json parse_json_text(const std::string& text, const std::string& source);

/// Finite numbers as numbers, +-inf and NaN as null.
Json json_number(double v);
/// Reads a number that may be null (null -> +inf).
double json_number_or_inf(const Json& j);

/// Typed access to a JSON object that remembers where it is, so every error names the file and
/// the JSON path ("/profiles/L/bs") and what was expected.
class JsonView {
 public:
  JsonView(const Json& j, std::string file, std::string path = "")
      : j_(&j), file_(std::move(file)), path_(std::move(path)) {}
  const Json& json() const { return *j_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  bool has(const std::string& key) const;
  JsonView at(const std::string& key) const;  ///< required object member
  JsonView at(std::size_t index) const;        ///< required array element
  std::size_t size() const;                    ///< array size (error if not an array)
  double number(const std::string& key) const;              ///< required finite number
  std::optional<double> optional_number(const std::string& key) const;
  double number_or(const std::string& key, double def) const;  ///< finite number, or def if absent
  /// Finite number, null for +infinity (JSON has no inf: "no limit"), or def if absent.
  double number_or_inf(const std::string& key, double def) const;
  std::string string(const std::string& key) const;
  int integer(const std::string& key) const;
  bool boolean(const std::string& key) const;
  std::vector<double> numbers(const std::string& key) const;  ///< array of finite numbers
  /// Error (code 3) at this path, or at path/key.
  [[noreturn]] void fail(const std::string& what, const std::string& key = "") const;
  /// Rejects members not in `allowed`, naming the first unknown one.
  void only_keys(const std::vector<std::string>& allowed) const;
  void expect_object() const;

 private:
  std::string child(const std::string& key) const { return path_ + "/" + key; }
  const Json* j_;
  std::string file_;
  std::string path_;
};

}  // namespace teletune
