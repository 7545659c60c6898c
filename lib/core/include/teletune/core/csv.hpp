#pragma once
// Streaming CSV reading and writing.
//
// The reader parses the header, then streams the file in fixed-size chunks and keeps only the
// columns asked for: memory is bounded by (rows x selected columns), never by the file size.
// Accepted: UTF-8 BOM, CRLF or LF line ends, '#' comment lines before the header, blank lines,
// delimiter ',' ';' or tab (detected from the header line unless given). Rejected with an
// InputError naming file, line and column: empty or duplicated header names, a row with the
// wrong number of fields, an empty or non-numeric cell, and (unless allowed) NaN/inf.
//
// A path ending in ".mat" (any case) is read as a MATLAB MAT-file instead (MAT5 or 7.3/HDF5, via
// matio): its variables become the columns (numeric vectors by variable name, an N x C matrix
// with a names variable, Simulink structures with time; see lib/core/src/mat_log.hpp for the
// conventions). For such files line_of_row holds the 1-based row index, not a file line, so a
// location "file.mat:N" means row N; delimiter() is ','. Of CsvReadOptions only allow_nonfinite
// and progress apply (called once, at the end): matio reads each variable whole, at open.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace teletune {

namespace detail {
class MatLog;
}

struct CsvReadOptions {
  char delimiter = 0;            ///< 0 = detect from the header line among , ; and tab
  bool allow_nonfinite = false;  ///< accept nan/inf cells (otherwise an error)
  /// Parsing threads for large files (reads of 1 MiB or more are cut at line ends, one part per
  /// thread); 0 = all cores. The values, rows and error messages are the same for any count.
  unsigned threads = 0;
  /// Called every ~16 MiB with (bytes read, total bytes); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Selected columns of a CSV file, column-major.
struct CsvTable {
  std::string file;
  std::vector<std::string> names;           ///< in the order requested
  std::vector<std::vector<double>> columns; ///< columns[k][row]
  std::vector<std::size_t> line_of_row;     ///< 1-based file line of each data row (.mat: row index)
  std::size_t rows() const { return columns.empty() ? 0 : columns.front().size(); }
  const std::vector<double>& column(std::string_view name) const;
};

class CsvReader {
 public:
  /// Opens `path` and reads its header. Throws InputError (missing file, empty file, bad header).
  explicit CsvReader(std::string path, CsvReadOptions options = {});
  const std::vector<std::string>& header() const { return header_; }
  char delimiter() const { return delim_; }
  bool has_column(std::string_view name) const;
  /// Index of a column; throws InputError listing the available columns.
  std::size_t column_index(std::string_view name) const;
  /// Streams the data rows and returns only the named columns.
  CsvTable read(const std::vector<std::string>& names);

 private:
  std::string path_;
  CsvReadOptions opt_;
  std::vector<std::string> header_;
  char delim_ = ',';
  std::size_t header_line_ = 0;
  std::size_t data_offset_ = 0;  // byte offset of the first data line
  std::shared_ptr<const detail::MatLog> mat_;  // set for a .mat file: all its columns, read at open
};

/// Progress reporter for readers whose CsvReadOptions::progress is empty, called with (file,
/// bytes read, total bytes; 0 if unknown) every ~16 MiB and at the end. Library code never
/// prints: the CLI installs one that writes to stderr. Empty by default; not thread-safe to set
/// while files are being read.
using CsvProgressHook = std::function<void(const std::string&, std::size_t, std::size_t)>;
void set_csv_progress_hook(CsvProgressHook hook);

/// Convenience: read the named columns of a file.
CsvTable read_csv_columns(const std::string& path, const std::vector<std::string>& names,
                          CsvReadOptions options = {});

/// Formats a double for CSV: shortest round-trip representation; non-finite -> empty cell.
std::string csv_number(double v);

/// Joins cells with ',' quoting any cell containing a delimiter, quote or newline.
std::string csv_row(const std::vector<std::string>& cells);

}  // namespace teletune
