#include "teletune/core/csv.hpp"
#include "teletune/core/memory.hpp"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <memory>
#include <thread>
#include <unordered_set>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "mat_log.hpp"
#include "teletune/core/error.hpp"

namespace teletune {
namespace {

CsvNoteHook& note_hook() {
  static CsvNoteHook hook;
  return hook;
}
void emit_note(const std::string& file, const std::string& msg) {
  if (note_hook()) note_hook()(file, msg);
}

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

FilePtr open_or_throw(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw InputError({path}, fmt::format("cannot open file: {}", std::strerror(errno)));
  return f;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string> split_header(std::string_view line, char delim) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur.push_back('"');
          ++i;
        } else {
          quoted = false;
        }
      } else {
        cur.push_back(c);
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == delim) {
      out.emplace_back(trim(cur));
      cur.clear();
    } else {
      cur.push_back(c);
    }
  }
  out.emplace_back(trim(cur));
  return out;
}

/// Parses a numeric cell; returns false if it is not a number.
bool parse_number(std::string_view cell, double& v) {
  cell = trim(cell);
  if (cell.size() >= 2 && cell.front() == '"' && cell.back() == '"') cell = cell.substr(1, cell.size() - 2);
  if (cell.empty()) return false;
  const char* b = cell.data();
  const char* e = b + cell.size();
  if (*b == '+') ++b;
  auto [p, ec] = std::from_chars(b, e, v);
  return ec == std::errc() && p == e;
}

/// True if the 8 bytes at p are all ASCII digits (SWAR, as in fast_float).
inline bool eight_digits(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  return ((v & 0xF0F0F0F0F0F0F0F0u) | (((v + 0x0606060606060606u) & 0xF0F0F0F0F0F0F0F0u) >> 4)) ==
         0x3333333333333333u;
}
/// The value of 8 ASCII digits at p (little-endian SWAR).
inline std::uint64_t parse_eight_digits(const char* p) {
  std::uint64_t v;
  std::memcpy(&v, p, 8);
  v -= 0x3030303030303030u;
  v = (v * 10) + (v >> 8);
  v = (((v & 0x000000FF000000FFu) * 0x000F424000000064u) +
       (((v >> 16) & 0x000000FF000000FFu) * 0x0000271000000001u)) >> 32;
  return v & 0xFFFFFFFFu;
}
/// Appends the digits at p to m; returns the end of the digits.
inline const char* scan_digits(const char* p, const char* e, std::uint64_t& m) {
  while (std::endian::native == std::endian::little && e - p >= 8 && eight_digits(p)) {
    m = m * 100000000u + parse_eight_digits(p);
    p += 8;
  }
  for (unsigned d; p != e && (d = static_cast<unsigned>(*p - '0')) <= 9; ++p) m = m * 10 + d;
  return p;
}

/// Clinger's fast path: a plain decimal "[-]digits[.digits][(e|E)[+-]digits]" with at most 2^53
/// as significand and a power of ten within 1e+-22 is one correctly rounded IEEE operation, so
/// the result equals std::from_chars's. Returns the end of the number, or null for anything else
/// (the caller then uses std::from_chars).
const char* scan_decimal(const char* p, const char* e, double& v) {
  static constexpr double kPow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                      1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                      1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};
  const bool neg = p != e && *p == '-';
  if (neg) ++p;
  const char* const int_begin = p;
  while (p != e && *p == '0') ++p;  // leading zeros are not significant
  std::uint64_t m = 0;             // wraps if more than 19 digits: rejected below
  const char* sig_begin = p;
  p = scan_digits(p, e, m);
  if (p == int_begin) return nullptr;
  std::ptrdiff_t sig = p - sig_begin;
  int e10 = 0;
  if (p != e && *p == '.') {
    const char* const frac_begin = ++p;
    if (sig == 0)
      while (p != e && *p == '0') ++p;
    sig_begin = p;
    p = scan_digits(p, e, m);
    if (p == frac_begin) return nullptr;
    sig += p - sig_begin;
    e10 = -static_cast<int>(std::min<std::ptrdiff_t>(p - frac_begin, 100000));
  }
  if (sig > 19) return nullptr;
  if (p != e && (*p == 'e' || *p == 'E')) {
    ++p;
    const bool eneg = p != e && *p == '-';
    if (p != e && (*p == '-' || *p == '+')) ++p;
    int x = 0, nx = 0;
    for (; p != e && static_cast<unsigned>(*p - '0') <= 9; ++p) {
      if (++nx > 4) return nullptr;
      x = x * 10 + (*p - '0');
    }
    if (nx == 0) return nullptr;
    e10 += eneg ? -x : x;
  }
  if (m > (std::uint64_t{1} << 53)) return nullptr;
  double r = static_cast<double>(m);
  if (m != 0) {
    if (e10 < -22 || e10 > 22) return nullptr;
    r = e10 < 0 ? r / kPow10[-e10] : r * kPow10[e10];
  }
  v = neg ? -r : r;
  return p;
}

}  // namespace

const std::vector<double>& CsvTable::column(std::string_view name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return columns[k];
  throw InputError({file}, fmt::format("column '{}' was not read", name));
}

CsvReader::CsvReader(std::string path, CsvReadOptions options)
    : path_(std::move(path)), opt_(std::move(options)) {
  if (detail::is_mat_path(path_)) {
    mat_ = detail::MatLog::open(path_);
    header_ = mat_->names();
    return;
  }
  FilePtr f = open_or_throw(path_);
  // Read lines until the header (skipping blank and '#' lines).
  std::string line;
  std::size_t offset = 0;
  std::size_t lineno = 0;
  int c;
  bool found = false;
  while (!found) {
    line.clear();
    bool any = false;
    while ((c = std::fgetc(f.get())) != EOF) {
      any = true;
      ++offset;
      if (c == '\n') break;
      line.push_back(static_cast<char>(c));
      if (line.size() > (1u << 20))
        throw InputError({path_, lineno + 1}, "header line longer than 1 MiB: not a CSV log?");
    }
    if (!any) break;
    ++lineno;
    std::string_view sv(line);
    if (lineno == 1 && sv.size() >= 3 && static_cast<unsigned char>(sv[0]) == 0xEF &&
        static_cast<unsigned char>(sv[1]) == 0xBB && static_cast<unsigned char>(sv[2]) == 0xBF)
      sv.remove_prefix(3);  // UTF-8 byte order mark
    sv = trim(sv);
    if (sv.empty() || sv.front() == '#') {
      if (c == EOF) break;
      continue;
    }
    found = true;
    header_line_ = lineno;
    if (opt_.delimiter != 0) {
      delim_ = opt_.delimiter;
    } else {
      std::size_t nc = std::count(sv.begin(), sv.end(), ',');
      std::size_t ns = std::count(sv.begin(), sv.end(), ';');
      std::size_t nt = std::count(sv.begin(), sv.end(), '\t');
      delim_ = ',';
      if (ns > nc && ns >= nt) delim_ = ';';
      if (nt > nc && nt > ns) delim_ = '\t';
    }
    header_ = split_header(sv, delim_);
  }
  if (!found) throw InputError({path_}, "empty file: expected a header line of column names");
  data_offset_ = offset;
  std::unordered_set<std::string> seen;
  std::size_t named = header_.size();  // 1 + index of the last named column
  while (named > 0 && header_[named - 1].empty()) --named;
  if (named == 0) throw InputError({path_, header_line_}, "every column name in the header is empty");
  min_fields_ = named;
  blank_only_.assign(header_.size(), 0);
  std::size_t inner_empty = 0;
  for (std::size_t k = 0; k < header_.size(); ++k) {
    if (header_[k].empty()) {
      // Trailing ones are skipped; an inner one is accepted while its cells are blank.
      if (k < named) {
        blank_only_[k] = 1;
        ++inner_empty;
      }
      continue;
    }
    if (!seen.insert(header_[k]).second)
      throw InputError({path_, header_line_, k + 1, header_[k]}, "duplicated column name in the header");
  }
  if (named < header_.size())
    emit_note(path_, fmt::format("ignored {} trailing column(s) with an empty name in the header (line {})",
                     header_.size() - named, header_line_));
  if (inner_empty > 0)
    emit_note(path_, fmt::format("ignored {} column(s) with an empty name in the header (line {}); their cells "
                     "must be blank", inner_empty, header_line_));
  if (header_.size() == 1 && opt_.delimiter == 0) {
    double dummy;
    if (parse_number(header_[0], dummy))
      throw InputError({path_, header_line_}, "the first line is numeric: expected a header line of column names");
  }
}

bool CsvReader::has_column(std::string_view name) const {
  return !name.empty() && std::find(header_.begin(), header_.end(), name) != header_.end();
}

std::size_t CsvReader::column_index(std::string_view name) const {
  auto it = name.empty() ? header_.end() : std::find(header_.begin(), header_.end(), name);
  if (it == header_.end()) {
    std::string avail;
    for (std::size_t k = 0, shown = 0; k < header_.size() && shown < 40; ++k)
      if (!header_[k].empty()) avail += (shown++ ? ", " : "") + header_[k];
    if (header_.size() > 40) avail += ", ...";
    throw InputError({path_, header_line_},
                     fmt::format("no column named '{}' (columns: {})", name, avail));
  }
  return static_cast<std::size_t>(it - header_.begin());
}

std::string CsvReader::time_column(std::string_view requested) const {
  if (!requested.empty()) return header_[column_index(requested)];
  for (const char* name : {"time", "t"})
    if (has_column(name)) return name;
  throw InputError({path_, header_line_},
                   "no time column: neither 'time' nor 't' is in the header (name it with --time, or give "
                   "--sample-time where the command has it)");
}

namespace {

CsvProgressHook& progress_hook() {
  static CsvProgressHook hook;
  return hook;
}

/// How cells are accepted (from CsvReadOptions and the header).
struct ParseRules {
  bool accept_nonfinite = false;  // nan/inf cells kept
  bool missing_ok = false;        // empty cells read as NaN
  NonFinitePolicy policy = NonFinitePolicy::kError;
  std::size_t min_fields = 0;
  const std::vector<char>* blank_only = nullptr;
};

/// kDrop / kInterpolate on a table read with NaN for every missing cell.
void resolve_missing(CsvTable& t, NonFinitePolicy policy, const std::string& interpolate_by) {
  const std::size_t n = t.rows(), nc = t.columns.size();
  std::vector<char> bad(n, 0);
  std::size_t count = 0;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < nc && !bad[i]; ++k) bad[i] = !std::isfinite(t.columns[k][i]);
    if (bad[i] && count++ == 0) t.missing.first_line = t.line_of_row[i];
  }
  t.missing.rows_with_missing = count;
  if (count == 0) return;
  std::vector<char> drop(n, 0);
  if (policy == NonFinitePolicy::kDrop) {
    drop = bad;
  } else {
    // Abscissa: the named column if read (its own gaps are dropped rows), else the row index.
    const std::vector<double>* xcol = nullptr;
    for (std::size_t k = 0; k < nc; ++k)
      if (!interpolate_by.empty() && t.names[k] == interpolate_by) xcol = &t.columns[k];
    if (xcol)
      for (std::size_t i = 0; i < n; ++i) drop[i] = !std::isfinite((*xcol)[i]);
    auto x_at = [&](std::size_t i) { return xcol ? (*xcol)[i] : static_cast<double>(i); };
    for (std::size_t k = 0; k < nc; ++k) {
      std::vector<double>& c = t.columns[k];
      if (&c == xcol) continue;
      std::size_t prev = n;  // last valid row (n: none yet)
      for (std::size_t i = 0; i < n; ++i) {
        if (drop[i]) continue;
        if (std::isfinite(c[i])) {
          prev = i;
          continue;
        }
        std::size_t next = i + 1;
        while (next < n && (drop[next] || !std::isfinite(c[next]))) ++next;
        if (prev == n || next == n) {  // a gap at an edge: no neighbour on one side
          for (std::size_t j = i; j < next; ++j)
            if (!std::isfinite(c[j])) drop[j] = 1;
        } else {
          const double x0 = x_at(prev), x1 = x_at(next), y0 = c[prev], y1 = c[next];
          for (std::size_t j = i; j < next; ++j) {
            if (drop[j]) continue;
            const double a = x1 != x0 ? (x_at(j) - x0) / (x1 - x0) : 0.0;
            c[j] = y0 + a * (y1 - y0);
            ++t.missing.cells_interpolated;
          }
        }
        i = next - 1;
      }
    }
  }
  std::size_t w = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (drop[i]) continue;
    for (auto& c : t.columns) c[w] = c[i];
    t.line_of_row[w] = t.line_of_row[i];
    ++w;
  }
  t.missing.rows_dropped = n - w;
  for (auto& c : t.columns) c.resize(w);
  t.line_of_row.resize(w);
}

constexpr std::size_t kChunk = 4u << 20;     // bytes per read(2)
constexpr std::size_t kMaxLine = 1u << 20;   // longest data line accepted
constexpr std::size_t kProgressStep = 16u << 20;

/// Cells of one data line, split at the delimiter; parses the selected ones with from_chars and
/// skips the others with memchr. Errors are built out of line (cold path).
class RowParser {
 public:
  RowParser(const std::string& path, const std::vector<std::string>& header, char delim,
            const ParseRules& rules, const std::vector<int>& slot, CsvTable& t)
      : path_(path), header_(header), delim_(delim), allow_nonfinite_(rules.accept_nonfinite),
        missing_ok_(rules.missing_ok), policy_(rules.policy), t_(t), ncols_(header.size()),
        min_fields_(rules.min_fields), blank_only_(*rules.blank_only) {
    dest_.assign(ncols_, nullptr);
    for (std::size_t c = 0; c < ncols_; ++c)
      if (slot[c] >= 0) {
        dest_[c] = &t.columns[static_cast<std::size_t>(slot[c])];
        last_selected_ = c + 1;
      } else if (blank_only_[c]) {
        last_selected_ = c + 1;
      }
  }

  std::size_t lineno = 0;

  /// One line without its '\n' (a trailing '\r' is removed here).
  void parse(const char* b, const char* e) {
    ++lineno;
    if (static_cast<std::size_t>(e - b) > kMaxLine)
      throw InputError({path_, lineno}, "line longer than 1 MiB");
    if (e > b && e[-1] == '\r') --e;
    const char* p = b;
    while (p < e && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    if (p == e || *p == '#') return;  // blank line or comment
    std::size_t col = 0;
    const char* f = b;
    for (;;) {
      if (col >= last_selected_) {
        // No selected column left: only count the remaining fields.
        std::size_t n = col + 1 + static_cast<std::size_t>(std::count(f, e, delim_));
        if (n > ncols_) too_many_fields();
        if (n < min_fields_) wrong_count(n);
        break;
      }
      const char* fe;
      if (std::vector<double>* out = dest_[col]) {
        double v;
        fe = cell(f, e, col, v);
        out->push_back(v);
      } else {
        fe = static_cast<const char*>(std::memchr(f, delim_, static_cast<std::size_t>(e - f)));
        if (!fe) fe = e;
        if (blank_only_[col] && !trim(std::string_view(f, static_cast<std::size_t>(fe - f))).empty())
          unnamed_data(col, std::string_view(f, static_cast<std::size_t>(fe - f)));
      }
      ++col;
      if (fe == e) {
        if (col < min_fields_ || col > ncols_) wrong_count(col);
        break;
      }
      f = fe + 1;
    }
    t_.line_of_row.push_back(lineno);
  }

 private:
  /// Parses the cell starting at `b` (the line ends at `e`); returns the end of the cell.
  const char* cell(const char* b, const char* e, std::size_t col, double& v) const {
    if (b != e && *b != ' ' && *b != '\t' && *b != '"' && *b != '+') {
      const char* p = scan_decimal(b, e, v);
      if (!p) {  // the delimiter is never part of a number: parsing up to the line end is safe
        const auto r = std::from_chars(b, e, v);
        p = r.ec == std::errc() ? r.ptr : b;
      }
      if (p != b && (p == e || *p == delim_) && (allow_nonfinite_ || std::isfinite(v))) return p;
    }
    const char* d = static_cast<const char*>(std::memchr(b, delim_, static_cast<std::size_t>(e - b)));
    const char* fe = d ? d : e;
    v = slow_cell(std::string_view(b, static_cast<std::size_t>(fe - b)), col);
    return fe;
  }

  [[gnu::noinline]] double slow_cell(std::string_view cell, std::size_t col) const {
    double v;
    std::string_view shown = trim(cell);
    if (shown.empty() && missing_ok_) return std::numeric_limits<double>::quiet_NaN();
    if (!parse_number(cell, v)) {
      throw InputError({path_, lineno, col + 1, header_[col]},
                       shown.empty() ? std::string("empty cell: expected a number") + missing_hint()
                                     : fmt::format("expected a number, got '{}'", shown.substr(0, 40)));
    }
    if (!std::isfinite(v) && !allow_nonfinite_)
      throw InputError({path_, lineno, col + 1, header_[col]},
                       fmt::format("non-finite value '{}'{}", shown, missing_hint()));
    return v;
  }
  std::string missing_hint() const {
    return policy_ == NonFinitePolicy::kError
               ? " (missing values: --nan drop removes such rows, --nan interpolate fills them)"
               : std::string();
  }
  [[noreturn, gnu::noinline]] void unnamed_data(std::size_t col, std::string_view cell) const {
    throw InputError({path_, lineno, col + 1},
                     fmt::format("column {} has an empty name in the header but holds data ('{}'): "
                                 "name it in the header", col + 1, trim(cell).substr(0, 40)));
  }

  [[noreturn, gnu::noinline]] void too_many_fields() const {
    throw InputError({path_, lineno, ncols_ + 1},
                     fmt::format("too many fields: expected {} (as in the header), wrong delimiter?", ncols_));
  }
  [[noreturn, gnu::noinline]] void wrong_count(std::size_t n) const {
    throw InputError({path_, lineno, n},
                     fmt::format("{} fields where the header has {} (truncated row or wrong delimiter?)", n, ncols_));
  }

  const std::string& path_;
  const std::vector<std::string>& header_;
  const char delim_;
  const bool allow_nonfinite_;
  const bool missing_ok_;
  const NonFinitePolicy policy_;
  CsvTable& t_;
  const std::size_t ncols_;
  const std::size_t min_fields_;
  const std::vector<char>& blank_only_;
  std::size_t last_selected_ = 0;  // 1 + index of the last selected or blank-checked column
  std::vector<std::vector<double>*> dest_;  // per file column: output column or null
};

struct FdCloser {
  int fd;
  ~FdCloser() {
    if (fd >= 0) ::close(fd);
  }
};

/// Below this many bytes of whole lines in a read, parsing stays on the calling thread.
constexpr std::size_t kParallelMin = 1u << 20;

/// Parses the whole lines of [pos, end); returns the start of the partial line after them.
inline const char* parse_lines(RowParser& rp, const char* pos, const char* end) {
  for (;;) {
    const char* nl = static_cast<const char*>(std::memchr(pos, '\n', static_cast<std::size_t>(end - pos)));
    if (!nl) return pos;
    rp.parse(pos, nl);
    pos = nl + 1;
  }
}

/// Parses whole lines [b, e) on several threads: the range is cut at line ends into one part per
/// thread; part 0 goes to the main parser (its table, its line count), each other part to a
/// worker with a table of its own, appended in file order afterwards with the line numbers
/// shifted. The values are the same as a serial parse (each cell is parsed alone). An error in a
/// worker's part is found again by parsing that part serially with the right line numbers, so
/// the error reported is the first one in the file, with its true line, as when serial.
class ParallelLines {
 public:
  ParallelLines(unsigned threads, const std::string& path, const std::vector<std::string>& header,
                char delim, const ParseRules& rules, const std::vector<int>& slot, std::size_t ncols_out)
      : path_(path), header_(header), delim_(delim), rules_(rules), slot_(slot),
        tables_(threads > 1 ? threads - 1 : 0) {
    for (auto& t : tables_) {
      t.columns.resize(ncols_out);
      parsers_.push_back(std::make_unique<RowParser>(path, header, delim, rules, slot, t));
    }
  }
  unsigned threads() const { return static_cast<unsigned>(tables_.size()) + 1; }

  void parse(RowParser& main, CsvTable& out, const char* b, const char* e) {
    const std::size_t n = threads();
    std::vector<const char*> cut(n + 1, e);
    cut[0] = b;
    for (std::size_t i = 1; i < n; ++i) {
      const char* p = std::max(cut[i - 1], b + (static_cast<std::size_t>(e - b) * i) / n);
      const char* nl = p < e ? static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(e - p))) : nullptr;
      cut[i] = nl ? nl + 1 : e;
    }
    std::vector<std::exception_ptr> err(n);
    std::vector<std::thread> pool;
    pool.reserve(n - 1);
    for (std::size_t i = 1; i < n; ++i) {
      RowParser& w = *parsers_[i - 1];
      CsvTable& t = tables_[i - 1];
      for (auto& c : t.columns) c.clear();
      t.line_of_row.clear();
      w.lineno = 0;
      pool.emplace_back([&w, &err, &cut, i] {
        try {
          parse_lines(w, cut[i], cut[i + 1]);
        } catch (...) {
          err[i] = std::current_exception();
        }
      });
    }
    try {
      parse_lines(main, cut[0], cut[1]);
    } catch (...) {
      err[0] = std::current_exception();
    }
    for (auto& th : pool) th.join();
    if (err[0]) std::rethrow_exception(err[0]);
    for (std::size_t i = 1; i < n; ++i) {
      const std::size_t base = main.lineno;
      if (err[i]) {
        CsvTable scratch;
        scratch.columns.resize(out.columns.size());
        RowParser again(path_, header_, delim_, rules_, slot_, scratch);
        again.lineno = base;
        parse_lines(again, cut[i], cut[i + 1]);  // throws the error with its true line
        std::rethrow_exception(err[i]);
      }
      const CsvTable& t = tables_[i - 1];
      for (std::size_t k = 0; k < out.columns.size(); ++k)
        out.columns[k].insert(out.columns[k].end(), t.columns[k].begin(), t.columns[k].end());
      for (std::size_t line : t.line_of_row) out.line_of_row.push_back(base + line);
      main.lineno = base + parsers_[i - 1]->lineno;
    }
  }

 private:
  const std::string& path_;
  const std::vector<std::string>& header_;
  char delim_;
  ParseRules rules_;
  const std::vector<int>& slot_;
  std::vector<CsvTable> tables_;  // sized once: the parsers keep pointers into their columns
  std::vector<std::unique_ptr<RowParser>> parsers_;
};

}  // namespace

CsvTable CsvReader::read(const std::vector<std::string>& names) {
  const NonFinitePolicy policy = opt_.allow_nonfinite ? NonFinitePolicy::kAllow : opt_.nonfinite;
  auto finish_missing = [this](CsvTable& t, NonFinitePolicy pol) {
    resolve_missing(t, pol, opt_.interpolate_by);
    const MissingValues& m = t.missing;
    if (m.rows_with_missing == 0) return;
    if (pol == NonFinitePolicy::kDrop)
      emit_note(path_, fmt::format("--nan drop: dropped {} of {} data rows with a missing or non-finite value "
                                   "(first at line {})", m.rows_dropped, t.rows() + m.rows_dropped, m.first_line));
    else
      emit_note(path_, fmt::format("--nan interpolate: {} rows had a missing or non-finite value (first at line "
                                   "{}): {} cells interpolated linearly in {}, {} rows at the edges dropped",
                                   m.rows_with_missing, m.first_line, m.cells_interpolated,
                                   opt_.interpolate_by.empty() ? std::string("the row index") : opt_.interpolate_by,
                                   m.rows_dropped));
    if (t.rows() == 0) throw InputError({path_}, "no data row is left after removing the rows with missing values");
  };
  if (mat_) {
    std::vector<std::size_t> index;
    index.reserve(names.size());
    for (const auto& n : names) index.push_back(column_index(n));
    CsvTable t = mat_->read(index, names, policy != NonFinitePolicy::kError);
    if (policy == NonFinitePolicy::kDrop || policy == NonFinitePolicy::kInterpolate)
      finish_missing(t, policy);
    std::function<void(std::size_t, std::size_t)> progress = opt_.progress;
    if (!progress && progress_hook())
      progress = [this](std::size_t done, std::size_t all) { progress_hook()(path_, done, all); };
    if (progress) progress(mat_->file_size(), mat_->file_size());
    return t;
  }
  CsvTable t;
  t.file = path_;
  t.names = names;
  t.columns.resize(names.size());
  const std::size_t ncols = header_.size();
  // slot[c] = output column for file column c, or -1.
  std::vector<int> slot(ncols, -1);
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::size_t c = column_index(names[k]);
    if (slot[c] < 0) slot[c] = static_cast<int>(k);
  }
  std::vector<std::pair<std::size_t, std::size_t>> dup;  // (dest, src) pairs
  for (std::size_t k = 0; k < names.size(); ++k) {
    int s = slot[column_index(names[k])];
    if (s != static_cast<int>(k)) dup.emplace_back(k, static_cast<std::size_t>(s));
  }

  // Large sequential read(2)s into one buffer (chunk + the carried partial line): memory is
  // bounded by the buffer and the selected columns, whatever the file size.
  FdCloser fd{::open(path_.c_str(), O_RDONLY | O_CLOEXEC)};
  if (fd.fd < 0) throw InputError({path_}, fmt::format("cannot open file: {}", std::strerror(errno)));
  struct stat st {};
  const std::size_t total =
      ::fstat(fd.fd, &st) == 0 && S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) : 0;
#ifdef POSIX_FADV_SEQUENTIAL
  (void)::posix_fadvise(fd.fd, 0, 0, POSIX_FADV_SEQUENTIAL);
#endif
  if (::lseek(fd.fd, static_cast<off_t>(data_offset_), SEEK_SET) < 0) {
    // Not seekable (a pipe): skip the header bytes by reading them.
    std::vector<char> skip(data_offset_);
    std::size_t done = 0;
    while (done < data_offset_) {
      ssize_t g = ::read(fd.fd, skip.data() + done, data_offset_ - done);
      if (g <= 0) break;
      done += static_cast<std::size_t>(g);
    }
  }

  std::function<void(std::size_t, std::size_t)> progress = opt_.progress;
  if (!progress && progress_hook())
    progress = [this](std::size_t done, std::size_t all) { progress_hook()(path_, done, all); };

  ParseRules rules;
  rules.accept_nonfinite = policy != NonFinitePolicy::kError;
  rules.missing_ok = policy == NonFinitePolicy::kDrop || policy == NonFinitePolicy::kInterpolate;
  rules.policy = policy;
  rules.min_fields = min_fields_;
  rules.blank_only = &blank_only_;
  RowParser rp(path_, header_, delim_, rules, slot, t);
  rp.lineno = header_line_;
  const unsigned threads =
      opt_.threads > 0 ? opt_.threads : std::max(1u, std::thread::hardware_concurrency());
  // Read size: 4 MiB per thread, or the whole rest of a smaller file (small logs need no large
  // buffer).
  const std::size_t per_read = kChunk * threads;
  const std::size_t chunk = total > data_offset_ ? std::min(per_read, total - data_offset_ + 1)
                                                 : std::min<std::size_t>(per_read, 64u << 10);
  std::unique_ptr<ParallelLines> parallel;
  if (threads > 1 && chunk >= 2 * kParallelMin)
    parallel = std::make_unique<ParallelLines>(threads, path_, header_, delim_, rules, slot, t.columns.size());
  // Not value-initialised (a std::vector<char> would zero 2 chunks, up to 16 MiB, only to be
  // overwritten by read(2)).
  std::size_t buf_size = 2 * chunk;
  std::unique_ptr<char[]> buf(new char[buf_size]);
  advise_huge_pages(buf.get(), buf_size);
  std::size_t have = 0;  // bytes of a pending partial line at buf start
  std::size_t bytes = data_offset_;
  std::size_t next_progress = bytes + kProgressStep;
  bool reserved = false;
  for (;;) {
    check_interrupted();  // SIGINT/SIGTERM while reading a large log: exit 128 + signal
    if (buf_size < have + chunk) {  // a line longer than one read
      std::unique_ptr<char[]> bigger(new char[have + chunk]);
      std::memcpy(bigger.get(), buf.get(), have);
      buf = std::move(bigger);
      buf_size = have + chunk;
    }
    ssize_t got;
    do {
      got = ::read(fd.fd, buf.get() + have, chunk);
    } while (got < 0 && errno == EINTR);
    if (got < 0)
      throw InputError({path_, rp.lineno + 1}, fmt::format("cannot read file: {}", std::strerror(errno)));
    const bool eof = got == 0;
    bytes += static_cast<std::size_t>(got);
    const char* const b = buf.get();
    const char* const end = b + have + static_cast<std::size_t>(got);
    if (!reserved && !eof && total > bytes) {
      // Reserve before the first read is parsed, from its bytes per line (+2 %), bounded by the
      // rows the rest of the file could hold at all (one byte per field): the columns are then
      // filled in place, in huge pages (reserve_huge), with no growth copies of the first part.
      reserved = true;
      const auto lines = static_cast<std::size_t>(std::count(b, end, '\n'));
      if (lines > 0) {
        const double per_row = static_cast<double>(end - b) / static_cast<double>(lines);
        const double rest = static_cast<double>(total - bytes);
        double est = static_cast<double>(lines) + 1.02 * rest / per_row + 16;
        est = std::min(est, static_cast<double>(lines) + rest / static_cast<double>(ncols) + 16);
        const auto n = static_cast<std::size_t>(est);
        for (auto& c : t.columns) reserve_huge(c, n);
        reserve_huge(t.line_of_row, n);
      }
    }
    const char* pos;
    const char* last_nl =
        parallel ? static_cast<const char*>(::memrchr(b, '\n', static_cast<std::size_t>(end - b))) : nullptr;
    if (last_nl && static_cast<std::size_t>(last_nl - b) >= kParallelMin) {
      parallel->parse(rp, t, b, last_nl + 1);
      pos = last_nl + 1;
    } else {
      pos = parse_lines(rp, b, end);
    }
    have = static_cast<std::size_t>(end - pos);
    if (eof) {
      if (have > 0) rp.parse(pos, end);
      break;
    }
    if (have > kMaxLine) throw InputError({path_, rp.lineno + 1}, "line longer than 1 MiB");
    if (have > 0) std::memmove(buf.get(), pos, have);
    if (progress && bytes >= next_progress) {
      progress(bytes, total);
      next_progress = bytes + kProgressStep;
    }
  }
  if (progress) progress(bytes, total);
  for (auto [dst, src] : dup) t.columns[dst] = t.columns[src];
  if (rules.missing_ok) finish_missing(t, policy);
  return t;
}

void set_csv_progress_hook(CsvProgressHook hook) { progress_hook() = std::move(hook); }
void set_csv_note_hook(CsvNoteHook hook) { note_hook() = std::move(hook); }

const char* to_string(NonFinitePolicy p) noexcept {
  switch (p) {
    case NonFinitePolicy::kError: return "error";
    case NonFinitePolicy::kAllow: return "allow";
    case NonFinitePolicy::kDrop: return "drop";
    case NonFinitePolicy::kInterpolate: return "interpolate";
  }
  return "?";
}
bool nonfinite_policy_from_string(std::string_view s, NonFinitePolicy& p) noexcept {
  for (NonFinitePolicy v : {NonFinitePolicy::kError, NonFinitePolicy::kAllow, NonFinitePolicy::kDrop,
                            NonFinitePolicy::kInterpolate})
    if (s == to_string(v)) {
      p = v;
      return true;
    }
  return false;
}

CsvTable read_csv_columns(const std::string& path, const std::vector<std::string>& names,
                          CsvReadOptions options) {
  CsvReader r(path, std::move(options));
  return r.read(names);
}

std::string csv_number(double v) {
  if (!std::isfinite(v)) return {};
  char b[64];
  auto [p, ec] = std::to_chars(b, b + sizeof b, v);
  (void)ec;
  return std::string(b, p);
}

std::string csv_row(const std::vector<std::string>& cells) {
  std::string out;
  for (std::size_t k = 0; k < cells.size(); ++k) {
    if (k) out.push_back(',');
    const std::string& c = cells[k];
    if (c.find_first_of(",\"\n;\t") != std::string::npos) {
      out.push_back('"');
      for (char ch : c) {
        if (ch == '"') out.push_back('"');
        out.push_back(ch);
      }
      out.push_back('"');
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace teletune
