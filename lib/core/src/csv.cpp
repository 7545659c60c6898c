#include "teletune/core/csv.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <unordered_set>

#include <fmt/format.h>

#include "teletune/core/error.hpp"

namespace teletune {
namespace {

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

}  // namespace

const std::vector<double>& CsvTable::column(std::string_view name) const {
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k] == name) return columns[k];
  throw InputError({file}, fmt::format("column '{}' was not read", name));
}

CsvReader::CsvReader(std::string path, CsvReadOptions options)
    : path_(std::move(path)), opt_(std::move(options)) {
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
  for (std::size_t k = 0; k < header_.size(); ++k) {
    if (header_[k].empty())
      throw InputError({path_, header_line_, k + 1}, "empty column name in the header");
    if (!seen.insert(header_[k]).second)
      throw InputError({path_, header_line_, k + 1, header_[k]}, "duplicated column name in the header");
  }
  if (header_.size() == 1 && opt_.delimiter == 0) {
    double dummy;
    if (parse_number(header_[0], dummy))
      throw InputError({path_, header_line_}, "the first line is numeric: expected a header line of column names");
  }
}

bool CsvReader::has_column(std::string_view name) const {
  return std::find(header_.begin(), header_.end(), name) != header_.end();
}

std::size_t CsvReader::column_index(std::string_view name) const {
  auto it = std::find(header_.begin(), header_.end(), name);
  if (it == header_.end()) {
    std::string avail;
    for (std::size_t k = 0; k < header_.size() && k < 40; ++k) avail += (k ? ", " : "") + header_[k];
    if (header_.size() > 40) avail += ", ...";
    throw InputError({path_, header_line_},
                     fmt::format("no column named '{}' (columns: {})", name, avail));
  }
  return static_cast<std::size_t>(it - header_.begin());
}

CsvTable CsvReader::read(const std::vector<std::string>& names) {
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

  FilePtr f = open_or_throw(path_);
  std::fseek(f.get(), 0, SEEK_END);
  const long total_l = std::ftell(f.get());
  const std::size_t total = total_l > 0 ? static_cast<std::size_t>(total_l) : 0;
  std::fseek(f.get(), static_cast<long>(data_offset_), SEEK_SET);

  constexpr std::size_t kChunk = 1u << 20;
  std::vector<char> buf(kChunk * 2);
  std::size_t have = 0;       // bytes of a pending partial line at buf start
  std::size_t lineno = header_line_;
  std::size_t bytes = data_offset_;
  std::size_t next_progress = bytes + (16u << 20);
  bool eof = false;

  auto parse_line = [&](std::string_view line) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    std::string_view tl = trim(line);
    if (tl.empty() || tl.front() == '#') return;
    std::size_t col = 0;
    std::size_t start = 0;
    for (std::size_t i = 0; i <= line.size(); ++i) {
      if (i == line.size() || line[i] == delim_) {
        if (col >= ncols)
          throw InputError({path_, lineno, col + 1},
                           fmt::format("too many fields: expected {} (as in the header), wrong delimiter?", ncols));
        if (slot[col] >= 0) {
          std::string_view cell = line.substr(start, i - start);
          double v;
          if (!parse_number(cell, v)) {
            std::string_view shown = trim(cell);
            throw InputError({path_, lineno, col + 1, header_[col]},
                             shown.empty() ? std::string("empty cell: expected a number")
                                           : fmt::format("expected a number, got '{}'",
                                                         shown.substr(0, 40)));
          }
          if (!std::isfinite(v) && !opt_.allow_nonfinite)
            throw InputError({path_, lineno, col + 1, header_[col]},
                             fmt::format("non-finite value '{}'", trim(cell)));
          t.columns[static_cast<std::size_t>(slot[col])].push_back(v);
        }
        ++col;
        start = i + 1;
      }
    }
    if (col != ncols)
      throw InputError({path_, lineno, col},
                       fmt::format("{} fields where the header has {} (truncated row or wrong delimiter?)", col, ncols));
    t.line_of_row.push_back(lineno);
  };

  while (!eof) {
    std::size_t got = std::fread(buf.data() + have, 1, kChunk, f.get());
    if (got == 0) eof = true;
    bytes += got;
    std::size_t end = have + got;
    std::size_t pos = 0;
    for (;;) {
      const void* nl = std::memchr(buf.data() + pos, '\n', end - pos);
      if (!nl) break;
      std::size_t e = static_cast<std::size_t>(static_cast<const char*>(nl) - buf.data());
      parse_line(std::string_view(buf.data() + pos, e - pos));
      pos = e + 1;
    }
    have = end - pos;
    if (have > 0) std::memmove(buf.data(), buf.data() + pos, have);
    if (eof && have > 0) {
      parse_line(std::string_view(buf.data(), have));
      have = 0;
    }
    if (have > kChunk) throw InputError({path_, lineno + 1}, "line longer than 1 MiB");
    if (opt_.progress && bytes >= next_progress) {
      opt_.progress(bytes, total);
      next_progress = bytes + (16u << 20);
    }
  }
  if (opt_.progress) opt_.progress(bytes, total);
  for (auto [dst, src] : dup) t.columns[dst] = t.columns[src];
  return t;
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
