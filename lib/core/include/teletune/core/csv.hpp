#pragma once
// Streaming CSV reading and writing.
//
// The reader parses the header, then streams the file in fixed-size chunks and keeps only the
// columns asked for: memory is bounded by (rows x selected columns), never by the file size.
// Accepted: UTF-8 BOM, CRLF or LF line ends, '#' comment lines before the header, blank lines,
// delimiter ',' ';' or tab (detected from the header line unless given). Columns with an empty
// name are ignored (with a note) when they trail the named ones (e.g. "t,x,,": rows may then
// have the named fields only, or all of them) or when every cell of theirs is blank; an
// empty-named column holding data is an error. Rejected with an InputError naming file, line and
// column: duplicated header names, a row with the wrong number of fields, a non-numeric cell,
// and, under NonFinitePolicy::kError (the default), an empty cell or NaN/inf.
//
// Missing values (NonFinitePolicy): kError refuses them with the line, column and a hint;
// kAllow keeps NaN/inf cells as they are (an empty cell is still an error); kDrop reads empty and
// non-finite cells of the selected columns as missing and removes every row that has one;
// kInterpolate fills each gap linearly between the nearest valid rows of that column (abscissa:
// the column `interpolate_by` when it is read, else the row index) and drops the rows of leading
// or trailing gaps, which have no valid neighbour on one side. CsvTable::missing counts what was
// done; a note says it (set_csv_note_hook).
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

/// What a missing (empty) or non-finite cell of a selected column does (see the file comment).
enum class NonFinitePolicy : int { kError = 0, kAllow = 1, kDrop = 2, kInterpolate = 3 };
const char* to_string(NonFinitePolicy p) noexcept;
/// "error", "allow", "drop", "interpolate"; false for anything else.
bool nonfinite_policy_from_string(std::string_view s, NonFinitePolicy& p) noexcept;

struct CsvReadOptions {
  char delimiter = 0;            ///< 0 = detect from the header line among , ; and tab
  bool allow_nonfinite = false;  ///< same as nonfinite = kAllow (kept for existing callers)
  NonFinitePolicy nonfinite = NonFinitePolicy::kError;
  /// kInterpolate: abscissa column (e.g. the time column) when it is among the columns read;
  /// empty or not read = the row index. Rows where it is itself missing are dropped.
  std::string interpolate_by;
  /// Parsing threads for large files (reads of 1 MiB or more are cut at line ends, one part per
  /// thread); 0 = all cores. The values, rows and error messages are the same for any count.
  unsigned threads = 0;
  /// Called every ~16 MiB with (bytes read, total bytes); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
};

/// What the reader did with missing values (NonFinitePolicy kDrop / kInterpolate).
struct MissingValues {
  std::size_t rows_with_missing = 0;   ///< data rows with an empty or non-finite selected cell
  std::size_t rows_dropped = 0;        ///< rows removed (kDrop: all of those; kInterpolate: edges)
  std::size_t cells_interpolated = 0;  ///< cells filled by linear interpolation
  std::size_t first_line = 0;          ///< file line of the first such row (0: none)
};

/// Selected columns of a CSV file, column-major.
struct CsvTable {
  std::string file;
  std::vector<std::string> names;           ///< in the order requested
  std::vector<std::vector<double>> columns; ///< columns[k][row]
  std::vector<std::size_t> line_of_row;     ///< 1-based file line of each data row (.mat: row index)
  MissingValues missing;                    ///< counts of the NonFinitePolicy's work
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
  /// The time column: `requested` if not empty (it must exist), else "time", else "t" (the one
  /// default of every command). InputError naming the header line when none is there.
  std::string time_column(std::string_view requested = {}) const;
  /// CsvReadOptions::interpolate_by, once the header has told which column is time.
  void set_interpolate_by(std::string column) { opt_.interpolate_by = std::move(column); }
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
  std::vector<char> blank_only_;  // per file column: empty name, must hold blank cells only
  std::size_t min_fields_ = 0;    // fields a row may stop at (trailing empty-named columns omitted)
};

/// Progress reporter for readers whose CsvReadOptions::progress is empty, called with (file,
/// bytes read, total bytes; 0 if unknown) every ~16 MiB and at the end. Library code never
/// prints: the CLI installs one that writes to stderr. Empty by default; not thread-safe to set
/// while files are being read.
using CsvProgressHook = std::function<void(const std::string&, std::size_t, std::size_t)>;
void set_csv_progress_hook(CsvProgressHook hook);

/// Receiver of the reader's notes (ignored columns, dropped or interpolated rows), called with
/// (file, note). Library code never prints: the CLI installs one that writes to stderr. Empty by
/// default; not thread-safe to set while files are being read.
using CsvNoteHook = std::function<void(const std::string&, const std::string&)>;
void set_csv_note_hook(CsvNoteHook hook);

/// Convenience: read the named columns of a file.
CsvTable read_csv_columns(const std::string& path, const std::vector<std::string>& names,
                          CsvReadOptions options = {});

/// Formats a double for CSV: shortest round-trip representation; non-finite -> empty cell.
std::string csv_number(double v);

/// Joins cells with ',' quoting any cell containing a delimiter, quote or newline.
std::string csv_row(const std::vector<std::string>& cells);

}  // namespace teletune
