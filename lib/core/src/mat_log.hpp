#pragma once
// MATLAB .mat logs for CsvReader (private to lib/core; matio is a private dependency).
//
// Formats: MAT5 (MATLAB -v6 and -v7, compressed or not) and 7.3 (HDF5). MAT4 is rejected.
// The file's variables are turned into named columns of doubles, all of one length N:
//
//  1. Structures with time (Simulink To Workspace / signal logging, "Structure with time"): a
//     struct with fields `time` (N x 1, may be empty) and `signals` (1 x K struct array), each
//     signal with `values` (N x w) and optionally `label` and `blockName`. Columns: `time`, then
//     per signal its label (label_1..label_w if w > 1); an empty label falls back to the last
//     path component of blockName, then to `signal<k>`. Several such structs each give their
//     columns; identical time vectors share one `time` column, any other name present in
//     more than one struct becomes `<var>.<name>`. When a file holds such structs, only they
//     are read (other variables are ignored).
//  2. Otherwise numeric matrices with column names: an N x C matrix (any real numeric or
//     logical class, converted to double) named by a names variable with C entries (a cell
//     array of strings, 1 x C or C x 1, or a C-row space-padded char matrix). Pairing: `data`
//     with `names`; `<x>` with `<x>_names`; else, if the file holds exactly one numeric matrix
//     and exactly one names variable with C entries, those two. A C x N matrix whose names
//     count matches its rows only is read transposed.
//  3. Plus numeric vectors (N x 1 or 1 x N): one column each, named by the variable.
//     1 x 1 numeric variables (a sample time, a gain) are ignored.
// Columns come in the file's variable order (7.3 files list variables alphabetically); commands
// select them by name, so the order only shows in messages.
// Rejected with an InputError naming the file and the variable: not a MAT file or corrupt,
// no usable numeric data, complex or sparse data, 3-D (or higher) arrays, columns of different
// lengths, duplicated column names, and (unless allowed) non-finite values, reported with their
// 1-based row ("row N"; CsvTable::line_of_row holds the row index for MAT files).
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "teletune/core/csv.hpp"

namespace teletune::detail {

/// True if `path` ends in ".mat" (any case).
bool is_mat_path(std::string_view path);

class MatLog {
 public:
  /// Reads every usable variable of the file. Throws InputError.
  static std::shared_ptr<const MatLog> open(const std::string& path);
  const std::vector<std::string>& names() const { return names_; }
  std::size_t rows() const { return rows_; }
  std::size_t file_size() const { return file_size_; }  ///< bytes, for progress reports
  /// The columns at `index` (into names()), named `names`; checks them for non-finite values
  /// unless allowed. line_of_row is 1..rows.
  CsvTable read(const std::vector<std::size_t>& index, const std::vector<std::string>& names,
                bool allow_nonfinite) const;

  struct Column {
    std::string name;
    std::string source;  ///< e.g. "variable 'data' column 3", for error messages
    std::vector<double> values;
  };

 private:
  std::string path_;
  std::vector<std::string> names_;
  std::vector<Column> columns_;
  std::size_t rows_ = 0;
  std::size_t file_size_ = 0;
};

}  // namespace teletune::detail
