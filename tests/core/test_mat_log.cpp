// MATLAB .mat logs read through CsvReader. The fixtures are written here with matio's write API
// (no MATLAB or Octave needed), in MAT5 (compressed and not) and 7.3 (HDF5).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <matio.h>

#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"

using namespace teletune;
namespace fs = std::filesystem;

namespace {

std::vector<std::string>& made_paths() {
  static std::vector<std::string> paths;
  return paths;
}
/// Removes the files the tests made.
struct RemoveMadeFiles : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    for (const auto& p : made_paths()) fs::remove_all(p, ec);
  }
};
[[maybe_unused]] ::testing::Environment* const g_cleanup = ::testing::AddGlobalTestEnvironment(new RemoveMadeFiles);

/// Per-process names: several test_core runs (other build trees) may share /tmp.
std::string tmp_path(const std::string& name) {
  std::string p = (fs::temp_directory_path() / ("teletune_test_mat_" + std::to_string(::getpid()) + "_" + name)).string();
  made_paths().push_back(p);
  return p;
}

struct Format {
  const char* name;
  mat_ft version;
  matio_compression compression;
};
// Test names show the format, not the struct's bytes.
void PrintTo(const Format& f, std::ostream* os) { *os << f.name; }
const Format kFormats[] = {
    {"v7", MAT_FT_MAT5, MAT_COMPRESSION_ZLIB},
    {"v6", MAT_FT_MAT5, MAT_COMPRESSION_NONE},
    {"v73", MAT_FT_MAT73, MAT_COMPRESSION_NONE},
};

/// Writes variables to a new MAT-file; takes ownership of each variable.
class MatWriter {
 public:
  MatWriter(const std::string& path, const Format& f) : compression_(f.compression) {
    fs::remove(path);
    mat_ = Mat_CreateVer(path.c_str(), nullptr, f.version);
    if (!mat_) {
      ADD_FAILURE() << "Mat_CreateVer failed for " << path << " (" << f.name << ")";
    }
  }
  ~MatWriter() {
    if (mat_) Mat_Close(mat_);
  }
  MatWriter(const MatWriter&) = delete;
  MatWriter& operator=(const MatWriter&) = delete;
  MatWriter& add(matvar_t* v) {
    EXPECT_NE(v, nullptr);
    if (mat_ && v) {
      EXPECT_EQ(Mat_VarWrite(mat_, v, compression_), 0) << (v->name ? v->name : "");
    }
    Mat_VarFree(v);
    return *this;
  }

 private:
  mat_t* mat_ = nullptr;
  matio_compression compression_;
};

/// rows x cols double matrix from column-major values.
matvar_t* dmat(const char* name, std::size_t rows, std::size_t cols, std::vector<double> v) {
  size_t dims[2] = {rows, cols};
  EXPECT_EQ(v.size(), rows * cols);
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, v.data(), 0);
}
matvar_t* dcol(const char* name, std::vector<double> v) {
  const std::size_t n = v.size();
  return dmat(name, n, 1, std::move(v));
}

/// Char arrays are written as UTF-16 code units, as MATLAB and Octave do (ASCII here). (matio
/// 1.5.23 writes compressed UTF-8 char data that it cannot read back past the padding; files
/// from Octave with UTF-8 chars read fine.)
std::vector<std::uint16_t> utf16(const std::string& s) { return std::vector<std::uint16_t>(s.begin(), s.end()); }

matvar_t* str(const char* name, const std::string& s) {
  size_t dims[2] = {1, s.size()};
  auto copy = utf16(s);
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, copy.data(), 0);
}

/// Char matrix with one space-padded row per string.
matvar_t* char_matrix(const char* name, const std::vector<std::string>& rows) {
  std::size_t w = 0;
  for (const auto& r : rows) w = std::max(w, r.size());
  std::vector<std::uint16_t> data(rows.size() * w, ' ');
  for (std::size_t i = 0; i < rows.size(); ++i)
    for (std::size_t j = 0; j < rows[i].size(); ++j)
      data[j * rows.size() + i] = static_cast<unsigned char>(rows[i][j]);
  size_t dims[2] = {rows.size(), w};
  return Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, data.data(), 0);
}

matvar_t* cellstr(const char* name, const std::vector<std::string>& items, bool column = false) {
  size_t dims[2] = {column ? items.size() : 1, column ? 1 : items.size()};
  matvar_t* c = Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0);
  for (std::size_t i = 0; i < items.size(); ++i) Mat_VarSetCell(c, static_cast<int>(i), str(nullptr, items[i]));
  return c;
}

struct Signal {
  std::vector<double> values;  // column-major N x w
  std::size_t width = 1;
  std::string label, block;
};

/// Simulink "Structure with time": time N x 1 and signals 1 x K.
matvar_t* struct_with_time(const char* name, const std::vector<double>& time, const std::vector<Signal>& sigs) {
  const char* top_fields[] = {"time", "signals", "blockName", nullptr};
  size_t one[2] = {1, 1};
  matvar_t* s = Mat_VarCreateStruct2(name, 2, one, top_fields);
  Mat_VarSetStructFieldByName(s, "time", 0, dcol("time", time));
  Mat_VarSetStructFieldByName(s, "blockName", 0, str("blockName", "model/To Workspace"));
  const char* sig_fields[] = {"values", "dimensions", "label", "blockName", nullptr};
  size_t k[2] = {1, sigs.size()};
  matvar_t* arr = Mat_VarCreateStruct2("signals", 2, k, sig_fields);
  for (std::size_t i = 0; i < sigs.size(); ++i) {
    const auto& g = sigs[i];
    Mat_VarSetStructFieldByName(arr, "values", i, dmat("values", g.values.size() / g.width, g.width, g.values));
    Mat_VarSetStructFieldByName(arr, "dimensions", i, dmat("dimensions", 1, 1, {static_cast<double>(g.width)}));
    Mat_VarSetStructFieldByName(arr, "label", i, str("label", g.label));
    Mat_VarSetStructFieldByName(arr, "blockName", i, str("blockName", g.block));
  }
  Mat_VarSetStructFieldByName(s, "signals", 0, arr);
  return s;
}

std::string error_of(const std::string& path, CsvReadOptions o = {}) {
  try {
    CsvReader r(path, o);
    r.read(r.header());
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

class MatLogFormats : public ::testing::TestWithParam<Format> {
 protected:
  std::string path(const std::string& stem) const { return tmp_path(stem + "_" + GetParam().name + ".mat"); }
};

}  // namespace

TEST(MatLog, Mat73IsSupportedByThisMatio) {
  const std::string p = tmp_path("probe73.mat");
  fs::remove(p);
  mat_t* m = Mat_CreateVer(p.c_str(), nullptr, MAT_FT_MAT73);
  ASSERT_NE(m, nullptr) << "matio was built without HDF5: 7.3 files cannot be read";
  Mat_Close(m);
}

TEST_P(MatLogFormats, MatrixWithCellNames) {
  const auto p = path("matrix");
  MatWriter(p, GetParam())
      .add(dmat("data", 3, 3, {0, 0.004, 0.008, 1, 2, 3, -1.5, 2.5e-9, 7}))
      .add(cellstr("names", {"time", "tau_fw", "tau"}))
      .add(dmat("Ts", 1, 1, {0.004}));
  CsvReader r(p);
  EXPECT_EQ(r.header(), (std::vector<std::string>{"time", "tau_fw", "tau"}));
  EXPECT_TRUE(r.has_column("tau"));
  EXPECT_EQ(r.column_index("tau"), 2u);
  EXPECT_THROW(r.column_index("Ts"), InputError);
  CsvTable t = r.read({"tau", "time", "tau"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.column("tau"), (std::vector<double>{-1.5, 2.5e-9, 7}));
  EXPECT_EQ(t.columns[1], (std::vector<double>{0, 0.004, 0.008}));
  EXPECT_EQ(t.columns[2], t.columns[0]);
  EXPECT_EQ(t.line_of_row, (std::vector<std::size_t>{1, 2, 3}));
  EXPECT_EQ(t.file, p);
}

TEST_P(MatLogFormats, CharMatrixNamesPairedByConventionAndTransposed) {
  // One matrix and one names variable, any variable names: paired. Names given as a padded
  // char matrix; the matrix is stored C x N (names match its rows): read transposed.
  const auto p = path("charnames");
  MatWriter(p, GetParam())
      .add(dmat("logged", 2, 4, {0, 10, 1, 11, 2, 12, 3, 13}))
      .add(char_matrix("cols", {"t", "position"}))
      .add(str("comment", "bench run 3"));
  CsvReader r(p);
  ASSERT_EQ(r.header(), (std::vector<std::string>{"t", "position"}));
  CsvTable t = r.read({"t", "position"});
  EXPECT_EQ(t.column("t"), (std::vector<double>{0, 1, 2, 3}));
  EXPECT_EQ(t.column("position"), (std::vector<double>{10, 11, 12, 13}));
}

TEST_P(MatLogFormats, XNamesConventionWithVectorsAndOtherClasses) {
  const auto p = path("xnames");
  size_t dims[2] = {3, 1};
  std::int32_t i32[] = {-2, 0, 5};
  float f32[] = {0.5f, 0.25f, -1.0f};
  MatWriter(p, GetParam())
      .add(dmat("arm", 3, 2, {1, 2, 3, 4, 5, 6}))
      .add(cellstr("arm_names", {"q_1", "q_2"}, true))
      .add(dmat("hand", 3, 2, {7, 8, 9, 10, 11, 12}))
      .add(cellstr("hand_names", {"grip", "force"}))
      .add(dmat("time", 1, 3, {0, 0.1, 0.2}))  // row vector
      .add(Mat_VarCreate("count", MAT_C_INT32, MAT_T_INT32, 2, dims, i32, 0))
      .add(Mat_VarCreate("gain", MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f32, 0));
  CsvReader r(p);
  for (const char* n : {"q_1", "q_2", "grip", "force", "time", "count", "gain"}) EXPECT_TRUE(r.has_column(n)) << n;
  EXPECT_EQ(r.header().size(), 7u);
  CsvTable t = r.read({"time", "force", "count", "gain", "q_2"});
  EXPECT_EQ(t.column("time"), (std::vector<double>{0, 0.1, 0.2}));
  EXPECT_EQ(t.column("force"), (std::vector<double>{10, 11, 12}));
  EXPECT_EQ(t.column("count"), (std::vector<double>{-2, 0, 5}));
  EXPECT_EQ(t.column("gain"), (std::vector<double>{0.5, 0.25, -1.0}));
  EXPECT_EQ(t.column("q_2"), (std::vector<double>{4, 5, 6}));
}

TEST_P(MatLogFormats, SeparateVectors) {
  const auto p = path("vectors");
  MatWriter(p, GetParam())
      .add(dcol("time", {0, 1, 2, 3}))
      .add(dcol("tau_fw", {1, -1, 1, -1}))
      .add(dmat("tau", 1, 4, {0, 0.9, -0.8, 0.7}));
  CsvReader r(p);
  // Columns in the file's variable order (7.3 files list their variables alphabetically).
  auto header = r.header();
  std::sort(header.begin(), header.end());
  EXPECT_EQ(header, (std::vector<std::string>{"tau", "tau_fw", "time"}));
  EXPECT_EQ(r.read({"tau"}).column("tau"), (std::vector<double>{0, 0.9, -0.8, 0.7}));
}

TEST_P(MatLogFormats, StructureWithTime) {
  const auto p = path("swt");
  MatWriter(p, GetParam())
      .add(struct_with_time("logsout", {0, 0.5, 1},
                            {{{1, 2, 3}, 1, "tau_fw", "model/Controller"},
                             {{4, 5, 6, 7, 8, 9}, 2, "q", "model/Arm"},
                             {{10, 11, 12}, 1, "", "model/Sub/Motor torque"},
                             {{13, 14, 15}, 1, "", ""}}));
  CsvReader r(p);
  EXPECT_EQ(r.header(), (std::vector<std::string>{"time", "tau_fw", "q_1", "q_2", "Motor torque", "signal4"}));
  CsvTable t = r.read(r.header());
  EXPECT_EQ(t.column("time"), (std::vector<double>{0, 0.5, 1}));
  EXPECT_EQ(t.column("q_2"), (std::vector<double>{7, 8, 9}));
  EXPECT_EQ(t.column("Motor torque"), (std::vector<double>{10, 11, 12}));
  EXPECT_EQ(t.column("signal4"), (std::vector<double>{13, 14, 15}));
}

TEST_P(MatLogFormats, SeveralStructuresWithTime) {
  {  // same time vector: one `time`; a label in both structs gets the variable as prefix
    const auto p = path("swt2");
    MatWriter(p, GetParam())
        .add(struct_with_time("a", {0, 1}, {{{1, 2}, 1, "tau", ""}, {{3, 4}, 1, "x", ""}}))
        .add(struct_with_time("b", {0, 1}, {{{5, 6}, 1, "tau", ""}, {{7, 8}, 1, "y", ""}}))
        .add(dcol("ignored", {1, 2, 3}));
    CsvReader r(p);
    EXPECT_EQ(r.header(), (std::vector<std::string>{"time", "a.tau", "x", "b.tau", "y"}));
    EXPECT_EQ(r.read({"b.tau"}).column("b.tau"), (std::vector<double>{5, 6}));
  }
  {  // different time vectors: each is prefixed
    const auto p = path("swt3");
    MatWriter(p, GetParam())
        .add(struct_with_time("a", {0, 1}, {{{1, 2}, 1, "u", ""}}))
        .add(struct_with_time("b", {0, 2}, {{{5, 6}, 1, "v", ""}}));
    CsvReader r(p);
    EXPECT_EQ(r.header(), (std::vector<std::string>{"a.time", "u", "b.time", "v"}));
  }
  {  // the same label twice in one struct: an error naming both signals
    const auto p = path("swtdup");
    MatWriter(p, GetParam()).add(struct_with_time("s", {0, 1}, {{{1, 2}, 1, "u", ""}, {{3, 4}, 1, "u", ""}}));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("duplicated column name"), std::string::npos) << e;
    EXPECT_NE(e.find("s.signals(1)"), std::string::npos) << e;
    EXPECT_NE(e.find("s.signals(2)"), std::string::npos) << e;
  }
}

TEST_P(MatLogFormats, Errors) {
  {
    const auto p = path("mismatch");
    MatWriter(p, GetParam()).add(dcol("time", {0, 1, 2})).add(dcol("tau", {0, 1}));
    const std::string e = error_of(p);
    EXPECT_NE(e.find(p), std::string::npos) << e;
    EXPECT_NE(e.find("length mismatch"), std::string::npos) << e;
    EXPECT_NE(e.find("'tau' has 2"), std::string::npos) << e;
    EXPECT_NE(e.find("'time' has 3"), std::string::npos) << e;
  }
  {
    const auto p = path("complex");
    size_t dims[2] = {2, 1};
    double re[] = {1, 2}, im[] = {0, 1};
    mat_complex_split_t z{re, im};
    MatWriter(p, GetParam())
        .add(dcol("time", {0, 1}))
        .add(Mat_VarCreate("z", MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &z, MAT_F_COMPLEX));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("variable 'z': complex data is not supported"), std::string::npos) << e;
  }
  {
    const auto p = path("sparse");
    mat_uint32_t ir[] = {1}, jc[] = {0, 1, 1};
    double d[] = {3};
    mat_sparse_t sp{};
    sp.nzmax = 1;
    sp.ir = ir;
    sp.nir = 1;
    sp.jc = jc;
    sp.njc = 3;
    sp.ndata = 1;
    sp.data = d;
    size_t dims[2] = {2, 2};
    MatWriter(p, GetParam()).add(dcol("time", {0, 1})).add(Mat_VarCreate("sp", MAT_C_SPARSE, MAT_T_DOUBLE, 2, dims, &sp, 0));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("variable 'sp': sparse arrays are not supported"), std::string::npos) << e;
  }
  {
    const auto p = path("nonfinite");
    MatWriter(p, GetParam())
        .add(dmat("data", 4, 2, {0, 1, 2, 3, 5, 6, std::numeric_limits<double>::quiet_NaN(), 8}))
        .add(cellstr("names", {"time", "tau"}));
    const std::string e = error_of(p);
    EXPECT_NE(e.find(p + ":3 (column 'tau')"), std::string::npos) << e;
    EXPECT_NE(e.find("variable 'data' column 2"), std::string::npos) << e;
    EXPECT_NE(e.find("row 3"), std::string::npos) << e;
    CsvReadOptions o;
    o.allow_nonfinite = true;
    EXPECT_EQ(error_of(p, o), "no error");
    CsvReader r(p, o);
    EXPECT_TRUE(std::isnan(r.read({"tau"}).column("tau")[2]));
    // Only the columns asked for are checked, as for CSV.
    CsvReader r2(p);
    EXPECT_EQ(r2.read({"time"}).rows(), 4u);
  }
  {
    const auto p = path("threed");
    size_t dims[3] = {2, 2, 2};
    double v[8] = {};
    MatWriter(p, GetParam()).add(Mat_VarCreate("cube", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, v, 0));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("variable 'cube': 3-D array (2 x 2 x 2) is not supported"), std::string::npos) << e;
  }
  {
    const auto p = path("nonames");
    MatWriter(p, GetParam()).add(dmat("m", 2, 2, {1, 2, 3, 4})).add(dcol("time", {0, 1}));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("variable 'm': numeric matrix (2 x 2) without column names"), std::string::npos) << e;
    EXPECT_NE(e.find("'m_names'"), std::string::npos) << e;
  }
  {
    const auto p = path("nodata");
    MatWriter(p, GetParam()).add(str("note", "nothing here")).add(dmat("Ts", 1, 1, {0.004}));
    const std::string e = error_of(p);
    EXPECT_NE(e.find("no usable numeric data"), std::string::npos) << e;
    EXPECT_NE(e.find("note (1 x 12)"), std::string::npos) << e;
  }
}

INSTANTIATE_TEST_SUITE_P(Formats, MatLogFormats, ::testing::ValuesIn(kFormats),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(MatLog, NotMatFiles) {
  const auto empty = tmp_path("empty.mat");
  std::ofstream(empty, std::ios::binary).flush();
  EXPECT_NE(error_of(empty).find(empty + ": empty file"), std::string::npos) << error_of(empty);

  const auto text = tmp_path("text.MAT");  // extension in any case: read as MAT
  std::ofstream(text, std::ios::binary) << "time,tau\n0,1\n1,2\n";
  EXPECT_NE(error_of(text).find(text + ": not a MATLAB MAT-file"), std::string::npos) << error_of(text);

  const auto dir = tmp_path("dir.mat");
  fs::create_directories(dir);
  EXPECT_NE(error_of(dir).find(dir + ": cannot read file"), std::string::npos) << error_of(dir);

  const auto missing = tmp_path("missing.mat");
  fs::remove(missing);
  EXPECT_NE(error_of(missing).find("cannot open file"), std::string::npos) << error_of(missing);

  // Truncated files of each format: an InputError, never a crash.
  for (const Format& f : kFormats) {
    const auto full = tmp_path(std::string("full_") + f.name + ".mat");
    std::vector<double> v(2000);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::sin(0.01 * static_cast<double>(i));
    MatWriter(full, f).add(dcol("time", v)).add(dcol("tau", v));
    std::ifstream in(full, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    for (std::size_t keep : {std::size_t{128}, std::size_t{200}, bytes.size() / 2, bytes.size() - 8}) {
      const auto cut = tmp_path(std::string("cut_") + f.name + ".mat");
      std::ofstream(cut, std::ios::binary) << bytes.substr(0, keep);
      const std::string e = error_of(cut);
      EXPECT_NE(e, "no error") << f.name << " truncated to " << keep;
      EXPECT_NE(e.find(cut), std::string::npos) << e;
    }
  }
}

TEST(MatLog, SameNumbersAsCsv) {
  // Random doubles of every magnitude, written as CSV (shortest round-trip) and as MAT5 and
  // 7.3: CsvReader gives bit-identical columns.
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  const std::size_t n = 5000;
  std::vector<std::string> names = {"time", "tau_fw", "tau"};
  std::vector<double> all(3 * n);
  std::string csv = "# a comment\ntime,tau_fw,tau\n";
  for (std::size_t i = 0; i < n; ++i) {
    all[i] = 0.004 * static_cast<double>(i);
    all[n + i] = u(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
    all[2 * n + i] = u(rng);
    csv += csv_row({csv_number(all[i]), csv_number(all[n + i]), csv_number(all[2 * n + i])}) + "\n";
  }
  const auto csv_path = tmp_path("same.csv");
  std::ofstream(csv_path, std::ios::binary) << csv;
  CsvTable want = read_csv_columns(csv_path, {"tau", "time", "tau_fw"});
  for (const Format& f : kFormats) {
    const auto p = tmp_path(std::string("same_") + f.name + ".mat");
    MatWriter(p, f).add(dmat("data", n, 3, all)).add(cellstr("names", names));
    std::size_t calls = 0;
    CsvReadOptions o;
    o.progress = [&](std::size_t done, std::size_t total) {
      ++calls;
      EXPECT_EQ(done, total);
    };
    CsvTable got = read_csv_columns(p, {"tau", "time", "tau_fw"}, o);
    EXPECT_EQ(got.names, want.names);
    ASSERT_EQ(got.columns.size(), want.columns.size());
    for (std::size_t k = 0; k < got.columns.size(); ++k) EXPECT_EQ(got.columns[k], want.columns[k]) << f.name << k;
    EXPECT_EQ(got.line_of_row.front(), 1u);
    EXPECT_EQ(got.line_of_row.back(), n);
    EXPECT_EQ(calls, 1u);
  }
}

TEST(MatLog, FilesWrittenByOctave) {
  // Committed fixtures from another writer (tests/core/mat/make_octave_fixtures.m): UTF-16 chars,
  // an int16 matrix, a struct array of signals.
  const std::string dir = std::string(TELETUNE_SOURCE_DIR) + "/tests/core/mat/";
  {
    CsvReader r(dir + "octave_matrix_v7.mat");
    ASSERT_EQ(r.header(), (std::vector<std::string>{"time", "tau_fw", "tau"}));
    CsvTable t = r.read({"tau", "time"});
    EXPECT_EQ(t.column("tau"), (std::vector<double>{-1.5, 2.5e-9, 7}));
    EXPECT_EQ(t.column("time"), (std::vector<double>{0, 0.004, 0.008}));
  }
  {
    CsvReader r(dir + "octave_charnames_v6.mat");
    ASSERT_EQ(r.header(), (std::vector<std::string>{"t", "position"}));
    EXPECT_EQ(r.read({"position"}).column("position"), (std::vector<double>{10, 11, 12}));
  }
  {
    CsvReader r(dir + "octave_swt_v7.mat");
    ASSERT_EQ(r.header(), (std::vector<std::string>{"time", "tau_fw", "joint q_1", "joint q_2"}));
    CsvTable t = r.read(r.header());
    EXPECT_EQ(t.column("time"), (std::vector<double>{0, 0.5, 1}));
    EXPECT_EQ(t.column("joint q_2"), (std::vector<double>{7, 8, 9}));
  }
}
