#include "mat_log.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <optional>
#include <unordered_map>

#include <sys/stat.h>

#include <fmt/format.h>
#include <matio.h>

#include "matio_lazy.hpp"
#include "teletune/core/error.hpp"

namespace teletune::detail {
namespace {

// matio reports problems through a global log function (stderr by default). Library code never
// prints: the last error or warning is kept and added to the InputError (matio 1.5.23 reports a
// truncated file only as warnings, "Unexpected end-of-file", and may still return the variable),
// plain and debug messages are dropped.
thread_local std::string g_last_matio_message;
extern "C" void teletune_matio_log(int level, char* message) {
  if ((level & (MATIO_LOG_LEVEL_ERROR | MATIO_LOG_LEVEL_CRITICAL | MATIO_LOG_LEVEL_WARNING)) != 0)
    g_last_matio_message = message ? message : "";
}
void install_matio_logger() {
  static std::once_flag once;
  std::call_once(once, [] { matio().LogInitFunc("teletune", teletune_matio_log); });
}
std::string matio_detail() {
  if (g_last_matio_message.empty()) return {};
  return fmt::format(" (matio: {})", g_last_matio_message);
}

struct MatCloser {
  void operator()(mat_t* m) const { matio().Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { matio().VarFree(v); }
};
using MatPtr = std::unique_ptr<mat_t, MatCloser>;
using VarPtr = std::unique_ptr<matvar_t, VarFreer>;

std::string dims_string(const matvar_t* v) {
  std::string s;
  for (int k = 0; k < v->rank; ++k) s += fmt::format("{}{}", k ? " x " : "", v->dims[k]);
  return s;
}

std::size_t numel(const matvar_t* v) {
  std::size_t n = 1;
  for (int k = 0; k < v->rank; ++k) n *= v->dims[k];
  return v->rank > 0 ? n : 0;
}

bool is_numeric_class(matio_classes c) {
  return c >= MAT_C_DOUBLE && c <= MAT_C_UINT64;
}

/// The MAT header check done before matio sees the file: a 128-byte header whose version (bytes
/// 124-125) is 0x0100 (MAT5) or 0x0200 (7.3) with the endian indicator "IM"/"MI" (bytes 126-127).
void check_header(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError({path}, fmt::format("cannot open file: {}", std::strerror(errno)));
  unsigned char h[128];
  const std::size_t got = std::fread(h, 1, sizeof h, f);
  const bool read_error = std::ferror(f) != 0;
  const int err = errno;
  std::fclose(f);
  if (read_error) throw InputError({path}, fmt::format("cannot read file: {}", std::strerror(err)));
  if (got == 0) throw InputError({path}, "empty file: expected a MATLAB .mat file");
  const bool im = got == sizeof h && ((h[126] == 'I' && h[127] == 'M') || (h[126] == 'M' && h[127] == 'I'));
  if (!im)
    throw InputError({path}, "not a MATLAB MAT-file (no MAT5 or 7.3 header; MAT4 files are not "
                             "supported: save with -v7 or -v7.3)");
  const unsigned version = h[126] == 'I' ? (h[125] << 8 | h[124]) : (h[124] << 8 | h[125]);
  if (version != 0x0100 && version != 0x0200)
    throw InputError({path}, fmt::format("unsupported MAT-file version 0x{:04x}", version));
}

/// Converts the real numeric data of `v` to doubles (column-major order kept).
template <class T>
void append_as_double(const void* data, std::size_t n, std::vector<double>& out) {
  const T* p = static_cast<const T*>(data);
  out.reserve(out.size() + n);
  for (std::size_t i = 0; i < n; ++i) out.push_back(static_cast<double>(p[i]));
}

class Loader {
 public:
  explicit Loader(std::string path) : path_(std::move(path)) {}

  [[noreturn]] void fail(const std::string& var, const std::string& what) const {
    throw InputError({path_}, var.empty() ? what : fmt::format("variable '{}': {}", var, what));
  }

  /// All values of a real numeric (or logical) array as doubles.
  std::vector<double> numbers(const matvar_t* v, const std::string& what) const {
    if (v->class_type == MAT_C_SPARSE) fail(what, "sparse arrays are not supported (use full())");
    if (!is_numeric_class(v->class_type))
      fail(what, "expected a numeric array");
    if (v->isComplex) fail(what, "complex data is not supported");
    if (v->rank > 2) fail(what, fmt::format("{}-D array ({}) is not supported: expected N x C", v->rank, dims_string(v)));
    const std::size_t n = numel(v);
    std::vector<double> out;
    if (n == 0) return out;
    if (!v->data) fail(what, "no data could be read (corrupt file?)" + matio_detail());
    switch (v->data_type) {
      case MAT_T_DOUBLE: append_as_double<double>(v->data, n, out); break;
      case MAT_T_SINGLE: append_as_double<float>(v->data, n, out); break;
      case MAT_T_INT8: append_as_double<std::int8_t>(v->data, n, out); break;
      case MAT_T_UINT8: append_as_double<std::uint8_t>(v->data, n, out); break;
      case MAT_T_INT16: append_as_double<std::int16_t>(v->data, n, out); break;
      case MAT_T_UINT16: append_as_double<std::uint16_t>(v->data, n, out); break;
      case MAT_T_INT32: append_as_double<std::int32_t>(v->data, n, out); break;
      case MAT_T_UINT32: append_as_double<std::uint32_t>(v->data, n, out); break;
      case MAT_T_INT64: append_as_double<std::int64_t>(v->data, n, out); break;
      case MAT_T_UINT64: append_as_double<std::uint64_t>(v->data, n, out); break;
      default: fail(what, fmt::format("unsupported numeric storage type {}", static_cast<int>(v->data_type)));
    }
    return out;
  }

  /// Rows of a char array as trimmed UTF-8 strings (a 1 x L char array is one string).
  std::vector<std::string> char_rows(const matvar_t* v, const std::string& what) const {
    std::vector<std::string> out;
    if (v->class_type != MAT_C_CHAR || v->rank != 2) fail(what, "expected a char array");
    const std::size_t rows = v->dims[0], cols = v->dims[1];
    const std::size_t n = rows * cols;
    if (n == 0) return std::vector<std::string>(rows);
    if (!v->data) fail(what, "no data could be read (corrupt file?)" + matio_detail());
    const std::size_t width = v->data_size > 0 ? static_cast<std::size_t>(v->data_size) : 1;
    auto unit = [&](std::size_t i) -> std::uint32_t {
      const auto* p = static_cast<const unsigned char*>(v->data);
      std::uint32_t u = 0;
      std::memcpy(&u, p + i * width, std::min<std::size_t>(width, 4));  // little-endian host
      if (width == 1) u &= 0xFFu;
      if (width == 2) u &= 0xFFFFu;
      return u;
    };
    for (std::size_t r = 0; r < rows; ++r) {
      std::string s;
      for (std::size_t c = 0; c < cols; ++c) {
        const std::uint32_t u = unit(c * rows + r);
        if (width == 1 || u < 0x80) {
          s.push_back(static_cast<char>(u));
        } else if (u < 0x800) {
          s.push_back(static_cast<char>(0xC0 | (u >> 6)));
          s.push_back(static_cast<char>(0x80 | (u & 0x3F)));
        } else {
          s.push_back(static_cast<char>(0xE0 | ((u >> 12) & 0x0F)));
          s.push_back(static_cast<char>(0x80 | ((u >> 6) & 0x3F)));
          s.push_back(static_cast<char>(0x80 | (u & 0x3F)));
        }
      }
      while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
      std::size_t b = 0;
      while (b < s.size() && s[b] == ' ') ++b;
      out.push_back(s.substr(b));
    }
    return out;
  }

  /// Column names held by `v` (a cell array of strings or a char matrix), or nullopt.
  std::optional<std::vector<std::string>> names_of(matvar_t* v) const {
    if (v->class_type == MAT_C_CHAR && v->rank == 2 && numel(v) > 0) return char_rows(v, v->name ? v->name : "");
    if (v->class_type != MAT_C_CELL || v->rank != 2 || (v->dims[0] != 1 && v->dims[1] != 1)) return std::nullopt;
    std::vector<std::string> out;
    const std::size_t n = numel(v);
    for (std::size_t i = 0; i < n; ++i) {
      matvar_t* c = matio().VarGetCell(v, static_cast<int>(i));
      if (!c || c->class_type != MAT_C_CHAR || c->rank != 2 || (c->dims[0] > 1)) return std::nullopt;
      const auto rows = char_rows(c, v->name ? v->name : "");
      out.push_back(rows.empty() ? std::string() : rows.front());
    }
    return out;
  }

  /// Label of one logged signal: label, else the last component of blockName, else signal<k>.
  std::string signal_label(matvar_t* sig, std::size_t k, const std::string& what) const {
    for (const char* field : {"label", "blockName"}) {
      matvar_t* f = matio().VarGetStructFieldByName(sig, field, k);
      if (!f || f->class_type != MAT_C_CHAR || numel(f) == 0) continue;
      const auto rows = char_rows(f, what + "." + field);
      std::string s = rows.empty() ? std::string() : rows.front();
      if (std::strcmp(field, "blockName") == 0) {
        const std::size_t slash = s.find_last_of('/');
        if (slash != std::string::npos) s = s.substr(slash + 1);
      }
      if (!s.empty()) return s;
    }
    return fmt::format("signal{}", k + 1);
  }

  struct Group {
    std::string var;
    std::vector<MatLog::Column> columns;
  };

  /// The columns of a "structure with time" variable.
  Group structure_with_time(matvar_t* v) const {
    const std::string var = v->name ? v->name : "";
    Group g{var, {}};
    if (numel(v) != 1) fail(var, fmt::format("structure with time must be 1 x 1, got {}", dims_string(v)));
    matvar_t* time = matio().VarGetStructFieldByName(v, "time", 0);
    matvar_t* signals = matio().VarGetStructFieldByName(v, "signals", 0);
    if (time && numel(time) > 0) {
      std::vector<double> t = numbers(time, var + ".time");
      if (time->dims[0] != 1 && time->dims[1] != 1)
        fail(var + ".time", fmt::format("expected a vector, got {}", dims_string(time)));
      g.columns.push_back({"time", fmt::format("variable '{}.time'", var), std::move(t)});
    }
    if (!signals || signals->class_type != MAT_C_STRUCT)
      fail(var, "field 'signals' is not a structure");
    const std::size_t k_count = numel(signals);
    for (std::size_t k = 0; k < k_count; ++k) {
      const std::string what = fmt::format("{}.signals({})", var, k + 1);
      matvar_t* values = matio().VarGetStructFieldByName(signals, "values", k);
      if (!values) fail(what, "no field 'values'");
      std::vector<double> data = numbers(values, what + ".values");
      const std::string label = signal_label(signals, k, what);
      const std::size_t n = values->rank == 2 ? values->dims[0] : 0;
      const std::size_t w = values->rank == 2 ? values->dims[1] : 0;
      if (n * w == 0) continue;
      for (std::size_t c = 0; c < w; ++c) {
        std::string name = w > 1 ? fmt::format("{}_{}", label, c + 1) : label;
        std::vector<double> col(data.begin() + static_cast<std::ptrdiff_t>(c * n),
                                data.begin() + static_cast<std::ptrdiff_t>((c + 1) * n));
        std::string src = w > 1 ? fmt::format("variable '{}.values' column {}", what, c + 1)
                                : fmt::format("variable '{}.values'", what);
        g.columns.push_back({std::move(name), std::move(src), std::move(col)});
      }
    }
    return g;
  }

  static bool is_structure_with_time(const matvar_t* v) {
    if (v->class_type != MAT_C_STRUCT) return false;
    char* const* f = matio().VarGetStructFieldnames(v);
    const unsigned nf = matio().VarGetNumberOfFields(const_cast<matvar_t*>(v));
    bool has_time = false, has_signals = false;
    for (unsigned i = 0; f && i < nf; ++i) {
      if (f[i] && std::strcmp(f[i], "time") == 0) has_time = true;
      if (f[i] && std::strcmp(f[i], "signals") == 0) has_signals = true;
    }
    return has_time && has_signals;
  }

  std::vector<MatLog::Column> load() {
    check_header(path_);
    install_matio_logger();
    g_last_matio_message.clear();
    MatPtr mat(matio().Open(path_.c_str(), MAT_ACC_RDONLY));
    if (!mat) throw InputError({path_}, "not a MATLAB MAT-file, or corrupt" + matio_detail());
    std::vector<VarPtr> vars;
    for (;;) {
      g_last_matio_message.clear();
      VarPtr v(matio().VarReadNext(mat.get()));
      if (!v) break;
      if (!v->name) continue;
      vars.push_back(std::move(v));
    }
    if (!g_last_matio_message.empty())
      throw InputError({path_}, fmt::format("corrupt MAT-file after {} variable(s){}", vars.size(), matio_detail()));

    // 1. Structures with time.
    std::vector<Group> groups;
    for (auto& v : vars)
      if (is_structure_with_time(v.get())) groups.push_back(structure_with_time(v.get()));
    if (!groups.empty()) return merge_groups(groups);

    // 2. Matrices with names, 3. vectors.
    std::unordered_map<std::string, matvar_t*> by_name;
    for (auto& v : vars) by_name[v->name] = v.get();
    std::vector<matvar_t*> matrices, vectors, name_vars;
    for (auto& v : vars) {
      matvar_t* p = v.get();
      const std::string name = p->name;
      if (p->class_type == MAT_C_SPARSE) fail(name, "sparse arrays are not supported (use full())");
      if (is_numeric_class(p->class_type)) {
        if (p->isComplex) fail(name, "complex data is not supported");
        if (p->rank > 2) fail(name, fmt::format("{}-D array ({}) is not supported: expected N x C", p->rank, dims_string(p)));
        const std::size_t r = p->dims[0], c = p->dims[1];
        if (r * c <= 1) continue;  // empty or scalar: a parameter, not a signal
        (r > 1 && c > 1 ? matrices : vectors).push_back(p);
      } else if (p->class_type == MAT_C_CELL || p->class_type == MAT_C_CHAR) {
        name_vars.push_back(p);
      }
    }
    std::map<const matvar_t*, const matvar_t*> pair;  // data variable -> names variable
    auto names_var_for = [&](const matvar_t* m) -> matvar_t* {
      const std::string n = m->name;
      if (auto it = by_name.find(n + "_names"); it != by_name.end()) return it->second;
      if (n == "data")
        if (auto it = by_name.find("names"); it != by_name.end()) return it->second;
      return nullptr;
    };
    for (matvar_t* m : matrices)
      if (matvar_t* nv = names_var_for(m)) pair[m] = nv;
    for (matvar_t* m : vectors)
      if (matvar_t* nv = names_var_for(m)) pair[m] = nv;
    if (matrices.size() == 1 && !pair.count(matrices.front())) {
      matvar_t* m = matrices.front();
      std::vector<matvar_t*> fits;
      for (matvar_t* nv : name_vars) {
        const auto names = names_of(nv);
        if (names && (names->size() == m->dims[1] || names->size() == m->dims[0])) fits.push_back(nv);
      }
      if (fits.size() == 1) pair[m] = fits.front();
    }

    std::vector<MatLog::Column> out;
    auto add_matrix = [&](matvar_t* m, const matvar_t* nv) {
      const std::string var = m->name;
      const auto names = names_of(const_cast<matvar_t*>(nv));
      if (!names)
        fail(nv->name, fmt::format("expected the column names of '{}': a cell array of strings or a char matrix", var));
      std::size_t r = m->dims[0], c = m->dims[1];
      bool transposed = false;
      if (names->size() != c) {
        if (names->size() == r) {
          transposed = true;
        } else {
          fail(nv->name, fmt::format("{} names for the {} columns of '{}' ({})", names->size(), c, var, dims_string(m)));
        }
      }
      std::vector<double> all = numbers(m, var);
      const std::size_t ncol = transposed ? r : c, nrow = transposed ? c : r;
      for (std::size_t k = 0; k < ncol; ++k) {
        std::vector<double> col(nrow);
        for (std::size_t i = 0; i < nrow; ++i) col[i] = transposed ? all[i * r + k] : all[k * r + i];
        out.push_back({(*names)[k], fmt::format("variable '{}' column {}", var, k + 1), std::move(col)});
      }
    };
    for (matvar_t* m : matrices) {
      auto it = pair.find(m);
      if (it == pair.end())
        fail(m->name, fmt::format("numeric matrix ({}) without column names: save a cell array of {} "
                                  "names as '{}_names'{}",
                                  dims_string(m), m->dims[1], m->name,
                                  matrices.size() > 1 ? " (the file holds several matrices)" : ""));
      add_matrix(m, it->second);
    }
    for (matvar_t* v : vectors) {
      if (auto it = pair.find(v); it != pair.end()) {
        add_matrix(v, it->second);
        continue;
      }
      out.push_back({v->name, fmt::format("variable '{}'", v->name), numbers(v, v->name)});
    }
    if (out.empty()) {
      std::string seen;
      for (std::size_t k = 0; k < vars.size() && k < 20; ++k)
        seen += fmt::format("{}{} ({})", k ? ", " : "", vars[k]->name, dims_string(vars[k].get()));
      throw InputError({path_}, fmt::format("no usable numeric data: expected numeric vectors, a numeric matrix "
                                            "with a names variable, or a Simulink structure with time{}",
                                            seen.empty() ? std::string(" (the file holds no variable: empty, truncated or corrupt?)")
                                                         : " (variables: " + seen + ")"));
    }
    return out;
  }

  /// Several structures with time: identical time vectors are shared, clashing names prefixed.
  std::vector<MatLog::Column> merge_groups(std::vector<Group>& groups) const {
    std::vector<MatLog::Column> out;
    // One shared `time` column when every group's time vector is identical.
    bool shared_time = groups.size() > 1;
    const std::vector<double>* t0 = nullptr;
    for (auto& g : groups) {
      const MatLog::Column* t = nullptr;
      for (const auto& c : g.columns)
        if (c.name == "time") t = &c;
      if (!t) {
        shared_time = false;
        break;
      }
      if (!t0) t0 = &t->values;
      else if (*t0 != t->values) shared_time = false;
    }
    std::unordered_map<std::string, int> count;
    for (auto& g : groups)
      for (auto& c : g.columns)
        if (!(shared_time && c.name == "time")) ++count[c.name];
    bool time_done = false;
    for (auto& g : groups)
      for (auto& c : g.columns) {
        if (shared_time && c.name == "time") {
          if (time_done) continue;
          time_done = true;
        } else if (count[c.name] > 1 && groups.size() > 1) {
          c.name = g.var + "." + c.name;
        }
        out.push_back(std::move(c));
      }
    return out;
  }

 private:
  std::string path_;
};

}  // namespace

bool is_mat_path(std::string_view path) {
  if (path.size() < 4) return false;
  std::string_view ext = path.substr(path.size() - 4);
  return ext[0] == '.' && std::tolower(static_cast<unsigned char>(ext[1])) == 'm' &&
         std::tolower(static_cast<unsigned char>(ext[2])) == 'a' &&
         std::tolower(static_cast<unsigned char>(ext[3])) == 't';
}

std::shared_ptr<const MatLog> MatLog::open(const std::string& path) {
  auto log = std::make_shared<MatLog>();
  log->path_ = path;
  log->columns_ = Loader(path).load();
  if (log->columns_.empty())
    throw InputError({path}, "no usable numeric data: the structures with time hold no samples");
  // Same length for all, unique names.
  const Column* first = &log->columns_.front();
  std::unordered_map<std::string, const Column*> seen;
  for (const auto& c : log->columns_) {
    if (c.values.size() != first->values.size())
      throw InputError({path, 0, 0, c.name},
                       fmt::format("length mismatch: {} has {} rows but {} has {}", c.source, c.values.size(),
                                   first->source, first->values.size()));
    if (c.name.empty()) throw InputError({path}, fmt::format("{}: empty column name", c.source));
    auto [it, fresh] = seen.emplace(c.name, &c);
    if (!fresh)
      throw InputError({path, 0, 0, c.name},
                       fmt::format("duplicated column name: {} and {}", it->second->source, c.source));
    log->names_.push_back(c.name);
  }
  log->rows_ = first->values.size();
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) log->file_size_ = static_cast<std::size_t>(st.st_size);
  return log;
}

CsvTable MatLog::read(const std::vector<std::size_t>& index, const std::vector<std::string>& names,
                      bool allow_nonfinite) const {
  CsvTable t;
  t.file = path_;
  t.names = names;
  t.columns.reserve(index.size());
  for (std::size_t k : index) {
    const Column& c = columns_.at(k);
    if (!allow_nonfinite)
      for (std::size_t i = 0; i < c.values.size(); ++i)
        if (!std::isfinite(c.values[i]))
          throw InputError({path_, i + 1, 0, c.name},
                           fmt::format("{}: non-finite value {} at row {}", c.source, c.values[i], i + 1));
    t.columns.push_back(c.values);
  }
  t.line_of_row.resize(rows_);
  for (std::size_t i = 0; i < rows_; ++i) t.line_of_row[i] = i + 1;
  return t;
}

}  // namespace teletune::detail
