#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>

#include <unistd.h>

#include <fmt/format.h>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"
#include "teletune/core/json.hpp"

using namespace teletune;
namespace fs = std::filesystem;

namespace {
/// The temporary-file prefix of this process: test processes of two builds (or of ctest -j)
/// never share a file. The files are removed at exit.
std::string tmp_prefix() {
  return (fs::temp_directory_path() / ("teletune_test_" + std::to_string(::getpid()) + "_")).string();
}
struct TmpFiles {
  std::vector<std::string> paths;
  ~TmpFiles() {
    std::error_code ec;
    for (const auto& p : paths) fs::remove(p, ec);
  }
};
std::string write_tmp(const std::string& name, const std::string& content) {
  static TmpFiles created;
  const std::string p = tmp_prefix() + name;
  std::ofstream(p, std::ios::binary) << content;
  created.paths.push_back(p);
  return p;
}
}  // namespace

TEST(Csv, ReadsSelectedColumnsWithBomCrlfAndComments) {
  auto p = write_tmp("a.csv", "\xEF\xBB\xBF# comment\r\ntime,x,y\r\n0,1,2\r\n0.1,3,4e-1\r\n\r\n");
  CsvTable t = read_csv_columns(p, {"y", "time"});
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.column("y")[1], 0.4);
  EXPECT_DOUBLE_EQ(t.column("time")[1], 0.1);
  EXPECT_EQ(t.line_of_row[0], 3u);
}

TEST(Csv, DetectsSemicolonAndTab) {
  auto p = write_tmp("b.csv", "a;b\n1;2\n");
  EXPECT_DOUBLE_EQ(read_csv_columns(p, {"b"}).column("b")[0], 2.0);
  auto q = write_tmp("c.csv", "a\tb\n1\t2\n");
  EXPECT_DOUBLE_EQ(read_csv_columns(q, {"a"}).column("a")[0], 1.0);
}

TEST(Csv, ErrorsNameFileLineAndColumn) {
  auto p = write_tmp("d.csv", "a,b\n1,2\n3,oops\n");
  try {
    read_csv_columns(p, {"a", "b"});
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().line, 3u);
    EXPECT_EQ(e.where().column, 2u);
    EXPECT_EQ(e.where().column_name, "b");
    EXPECT_NE(std::string(e.what()).find("oops"), std::string::npos);
    EXPECT_EQ(e.code(), ExitCode::kBadInput);
  }
  EXPECT_THROW(read_csv_columns(write_tmp("e.csv", "a,b\n1,2\n3\n"), {"a"}), InputError);
  EXPECT_THROW(read_csv_columns(write_tmp("f.csv", "a,a\n1,2\n"), {"a"}), InputError);
  EXPECT_THROW(read_csv_columns(write_tmp("g.csv", ""), {"a"}), InputError);
  EXPECT_THROW(read_csv_columns(write_tmp("h.csv", "a,b\n1,nan\n"), {"b"}), InputError);
  EXPECT_THROW(read_csv_columns(write_tmp("i.csv", "a,b\n1,2\n"), {"c"}), InputError);
  EXPECT_THROW(read_csv_columns(write_tmp("j.csv", "a,b\n1,\n"), {"b"}), InputError);
}

TEST(Csv, LargeFileAcrossChunks) {
  std::string s = "t,v\n";
  for (int i = 0; i < 200000; ++i) s += std::to_string(i) + "," + std::to_string(2 * i) + "\n";
  auto p = write_tmp("k.csv", s);
  CsvTable t = read_csv_columns(p, {"v"});
  ASSERT_EQ(t.rows(), 200000u);
  for (int i = 0; i < 200000; i += 9973) EXPECT_EQ(t.column("v")[static_cast<std::size_t>(i)], 2.0 * i);
}

TEST(Csv, NumberFormatting) {
  EXPECT_EQ(csv_number(0.1), "0.1");
  EXPECT_EQ(csv_number(1.0 / 0.0), "");
  EXPECT_EQ(csv_row({"a", "b,c"}), "a,\"b,c\"");
}

TEST(AtomicFile, UncommittedLeavesOldFile) {
  auto p = write_tmp("out.txt", "old");
  {
    AtomicOutputFile f(p);
    f.stream() << "new";
  }
  EXPECT_EQ(read_text_file(p), "old");
  {
    AtomicOutputFile f(p);
    f.stream() << "new";
    f.commit();
  }
  EXPECT_EQ(read_text_file(p), "new");
  EXPECT_THROW(AtomicOutputFile(p, {p}), UsageError);
}

TEST(Grid, ParseRange) {
  auto r = parse_range("1:100:3:log", "--vary bm");
  auto v = r.values();
  ASSERT_EQ(v.size(), 3u);
  EXPECT_NEAR(v[1], 10.0, 1e-12);
  EXPECT_THROW(parse_range("1:2", "x"), UsageError);
  EXPECT_THROW(parse_range("0:2:3:log", "x"), UsageError);
  EXPECT_THROW(parse_range("1:2:3.5", "x"), UsageError);
  EXPECT_THROW(parse_range("a:2:3", "x"), UsageError);
}

// ---------------------------------------------------------------- fast reader (chunked, SWAR)
namespace {
std::string read_error(const std::string& path, const std::vector<std::string>& names,
                       CsvReadOptions o = {}) {
  try {
    read_csv_columns(path, names, std::move(o));
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}
}  // namespace

TEST(CsvFast, NumbersMatchFromCharsBitForBit) {
  // Seeded random decimals of every shape the fast path handles (and some it hands to
  // std::from_chars: > 19 digits, > 2^53, exponents beyond 1e+-22): each value must be the
  // bit pattern std::from_chars gives for the same text.
  std::mt19937_64 rng(12345);
  std::string s = "x\n";
  std::vector<std::string> texts;
  for (int i = 0; i < 100000; ++i) {
    std::string t;
    if (rng() % 2) t += '-';
    const int ni = 1 + static_cast<int>(rng() % 12);
    const int nf = static_cast<int>(rng() % 14);
    if (rng() % 8 == 0) t += "000";
    for (int k = 0; k < ni; ++k) t += static_cast<char>('0' + rng() % 10);
    if (nf > 0) {
      t += '.';
      if (rng() % 4 == 0) t += "0000";
      for (int k = 0; k < nf; ++k) t += static_cast<char>('0' + rng() % 10);
    }
    if (rng() % 3 == 0) {
      t += (rng() % 2) ? 'e' : 'E';
      const int x = static_cast<int>(rng() % 61) - 30;
      t.append(x < 0 ? "-" : (rng() % 2 ? "+" : "")).append(std::to_string(std::abs(x)));
    }
    texts.push_back(t);
    s += t + "\n";
  }
  for (const char* t : {"0", "-0", "0.0", "-0.0", "9007199254740992", "9007199254740993", "1e22",
                        "1e23", "1e-22", "1e-23", "123456789012345678901234567890", "0.1", "1.5E+3",
                        "4.9406564584124654e-324", "1.7976931348623157e308", "00000000000000000000001"}) {
    texts.push_back(t);
    s += std::string(t) + "\n";
  }
  CsvTable tab = read_csv_columns(write_tmp("fast_num.csv", s), {"x"});
  ASSERT_EQ(tab.rows(), texts.size());
  for (std::size_t i = 0; i < texts.size(); ++i) {
    double want = 0;
    auto r = std::from_chars(texts[i].data(), texts[i].data() + texts[i].size(), want);
    ASSERT_EQ(r.ec, std::errc()) << texts[i];
    ASSERT_EQ(std::bit_cast<std::uint64_t>(tab.column("x")[i]), std::bit_cast<std::uint64_t>(want))
        << texts[i];
  }
}

TEST(CsvFast, RowsAndCrAcrossEveryChunkBoundaryPosition) {
  // Rows of 16 bytes "iiiiii,-jjjjjj\r\n"; a leading comment of `shift` + 2 bytes moves the read
  // boundaries (every 4 MiB of data) through every byte of a row: on the '\n', between '\r' and
  // '\n', inside a number, right after the delimiter.
  const int rows = 270000;  // 4.3 MB: crosses the first boundary
  for (int shift = 0; shift < 16; ++shift) {
    std::string s = "a,b\r\n#" + std::string(static_cast<std::size_t>(shift), 'c') + "\n";
    char line[32];
    for (int i = 0; i < rows; ++i) {
      std::snprintf(line, sizeof line, "%06d,-%06d\r\n", i % 1000000, (3 * i) % 1000000);
      s += line;
    }
    CsvTable t = read_csv_columns(write_tmp("bound.csv", s), {"b", "a"});
    ASSERT_EQ(t.rows(), static_cast<std::size_t>(rows)) << shift;
    for (int i = 0; i < rows; ++i) {
      ASSERT_EQ(t.column("a")[static_cast<std::size_t>(i)], i % 1000000) << shift << " " << i;
      ASSERT_EQ(t.column("b")[static_cast<std::size_t>(i)], -((3 * i) % 1000000)) << shift << " " << i;
    }
    EXPECT_EQ(t.line_of_row.back(), static_cast<std::size_t>(rows + 2));
  }
}

TEST(CsvFast, VeryLongLines) {
  // A cell padded to ~1 MiB is read; a longer line is refused with its line number, wherever
  // it falls relative to the read chunks, and so is a long last line without '\n'.
  const std::string pad(1000000, ' ');
  auto ok = write_tmp("long1.csv", "a,b\n1,2\n3," + pad + "4" + pad.substr(0, 40000) + "\n5,6\n");
  CsvTable t = read_csv_columns(ok, {"b"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.column("b")[1], 4.0);
  for (std::size_t lead : {0u, 3000000u, 4190000u}) {
    std::string s = "a,b\n";
    while (s.size() < lead) s += "1,2\n";
    const std::size_t line = 2 + (s.size() - 4) / 4;
    s += "3," + std::string(1100000, ' ') + "4\n7,8\n";
    const std::string e = read_error(write_tmp("long2.csv", s), {"a"});
    EXPECT_NE(e.find(fmt::format(":{}: line longer than 1 MiB", line)), std::string::npos) << e;
  }
  const std::string e = read_error(write_tmp("long3.csv", "a,b\n1,2\n3," + std::string(2100000, '9')), {"a"});
  EXPECT_NE(e.find(":3: line longer than 1 MiB"), std::string::npos) << e;
}

TEST(CsvFast, CellSyntaxAndMessagesAsBefore) {
  auto p = write_tmp("cells.csv",
                     "a,b,c\n"
                     " 1 ,\"2.5\",+3\r\n"
                     "\t\r\n"
                     "   # indented comment\n"
                     "-0,1e5 ,  -4E-1\n"
                     "7,8,9");  // no final newline
  CsvTable t = read_csv_columns(p, {"c", "a", "b", "a"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_EQ(t.column("a")[0], 1.0);
  EXPECT_EQ(t.columns[1][1], 0.0);
  EXPECT_TRUE(std::signbit(t.columns[1][1]));
  EXPECT_EQ(t.columns[3], t.columns[1]);  // a name asked twice
  EXPECT_EQ(t.column("b")[0], 2.5);
  EXPECT_EQ(t.column("b")[1], 1e5);
  EXPECT_EQ(t.column("c")[0], 3.0);
  EXPECT_EQ(t.column("c")[1], -0.4);
  EXPECT_EQ(t.column("c")[2], 9.0);
  EXPECT_EQ((std::vector<std::size_t>{2, 5, 6}), t.line_of_row);

  auto bad = [](const std::string& name, const std::string& content, const std::vector<std::string>& cols) {
    return read_error(write_tmp(name, content), cols);
  };
  const std::string f = tmp_prefix();
  EXPECT_EQ(bad("m1.csv", "a,b,c\n1,2,3\n1,2,3,4\n", {"a"}),
            f + "m1.csv:3:4: too many fields: expected 3 (as in the header), wrong delimiter?");
  EXPECT_EQ(bad("m2.csv", "a,b,c\n1,2,3\n1,2\n", {"a"}),
            f + "m2.csv:3:2: 2 fields where the header has 3 (truncated row or wrong delimiter?)");
  EXPECT_EQ(bad("m3.csv", "a,b,c\n1,2,3\n1,2\n", {"c"}),
            f + "m3.csv:3:2: 2 fields where the header has 3 (truncated row or wrong delimiter?)");
  EXPECT_EQ(bad("m4.csv", "a;b;c\n1;2;3\n1,5;2;3\n", {"a"}),
            f + "m4.csv:3:1 (column 'a'): expected a number, got '1,5'");
  EXPECT_EQ(bad("m5.csv", "a,b\n1,  \n", {"b"}), f + "m5.csv:2:2 (column 'b'): empty cell: expected a number (missing values: --nan drop removes such rows, --nan interpolate fills them)");
  EXPECT_EQ(bad("m6.csv", "a,b\n1,-inf\n", {"b"}), f + "m6.csv:2:2 (column 'b'): non-finite value '-inf'" +
                                                      " (missing values: --nan drop removes such rows, --nan interpolate fills them)");
  EXPECT_EQ(bad("m7.csv", "a,b\n1,1e400\n", {"b"}), f + "m7.csv:2:2 (column 'b'): expected a number, got '1e400'");
  EXPECT_EQ(bad("m8.csv", "a,b\n1,1.5e\n", {"b"}), f + "m8.csv:2:2 (column 'b'): expected a number, got '1.5e'");
  EXPECT_EQ(bad("m9.csv", "a,b\n1,0x10\n", {"b"}), f + "m9.csv:2:2 (column 'b'): expected a number, got '0x10'");
  EXPECT_EQ(bad("m10.csv", "a,b\n1,\"1,5\"\n", {"b"}),
            f + "m10.csv:2:2 (column 'b'): expected a number, got '\"1'");
  EXPECT_EQ(bad("m11.csv", "a,b\n1,2\n\n3,4,\n", {"a", "b"}),
            f + "m11.csv:4:3: too many fields: expected 2 (as in the header), wrong delimiter?");
  EXPECT_EQ(bad("m12.csv", "\xEF\xBB\xBF\n# only comments\n\n", {"a"}),
            f + "m12.csv: empty file: expected a header line of column names");
  EXPECT_EQ(bad("m13.csv", "a,b,a\n1,2,3\n", {"a"}),
            f + "m13.csv:1:3 (column 'a'): duplicated column name in the header");

  CsvReadOptions o;
  o.allow_nonfinite = true;
  CsvTable n = read_csv_columns(write_tmp("nf.csv", "a,b\n1,nan\n2,-inf\n3,inf\n"), {"b"}, o);
  EXPECT_TRUE(std::isnan(n.column("b")[0]));
  EXPECT_EQ(n.column("b")[1], -HUGE_VAL);
}

TEST(CsvFast, ProgressAndReserve) {
  std::string s = "t,v,w\n";
  for (int i = 0; i < 1500000; ++i) s += std::to_string(i) + ",1.25,-3\n";  // ~20 MB
  std::vector<std::pair<std::size_t, std::size_t>> calls;
  CsvReadOptions o;
  o.progress = [&](std::size_t done, std::size_t total) { calls.emplace_back(done, total); };
  CsvTable t = read_csv_columns(write_tmp("prog.csv", s), {"t", "w"}, o);
  ASSERT_EQ(t.rows(), 1500000u);
  EXPECT_EQ(t.column("t").back(), 1499999.0);
  ASSERT_GE(calls.size(), 2u);
  EXPECT_EQ(calls.back().first, s.size());
  EXPECT_EQ(calls.back().second, s.size());
  for (std::size_t k = 1; k < calls.size(); ++k) EXPECT_GE(calls[k].first, calls[k - 1].first);
  // The row-count estimate (bytes per row of the first chunk, whose rows are shorter here)
  // reserves at most ~10 % more than needed, plus reserve_huge's 2 MiB of slack (address space
  // for the huge-page advice, never written: teletune/core/memory.hpp).
  EXPECT_LE(t.column("t").capacity(), t.rows() * 110 / 100 + (std::size_t{2} << 20) / sizeof(double));
}

// JSON hardening (lib/core/src/json.cpp) lives beside the CSV tests: one core test program.
TEST(JsonHardening, DuplicateKeysOverflowAndDirectories) {
  auto msg = [](const std::string& text) {
    try {
      parse_json_text(text, "t.json");
    } catch (const InputError& e) {
      EXPECT_EQ(e.code(), ExitCode::kBadInput);
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(msg(R"({"a": 1, "b": {"c": [1, {"x": 1, "y": 2, "x": 3}]}})"),
            "t.json at /b/c/1/x: duplicated key 'x' (each key may appear once in an object)");
  EXPECT_EQ(msg(R"({"a": 1, "a": 1})"), "t.json at /a: duplicated key 'a' (each key may appear once in an object)");
  EXPECT_EQ(msg(R"([{"a": 1}, {"a": 2}, {"k/~": 0, "k/~": 1}])"),
            "t.json at /2/k~1~0: duplicated key 'k/~' (each key may appear once in an object)");
  EXPECT_EQ(msg("{\"a\": 1,\n \"b\": -1e400}"),
            "t.json:2:7: invalid JSON: number overflow parsing '-1e400' (beyond the double range)");
  EXPECT_EQ(parse_json_text(R"({"a": [{"a": 1}, {"a": 2}], "b": {"a": 3}})", "ok.json")["b"]["a"], 3);
  try {
    read_text_file(fs::temp_directory_path().string());
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------- parallel parsing
namespace {
/// ~12 MB: several reads of 4 MiB per thread, with blank and comment lines and CRLF ends
/// scattered through, so the cuts between threads fall on every kind of line.
std::string parallel_log(std::size_t rows, std::size_t bad_row = 0) {
  std::mt19937_64 rng(99);
  std::uniform_real_distribution<double> d(-1e3, 1e3);
  std::string s = "# comment\ntime,a,b,c,d\n";
  s.reserve(rows * 60);
  for (std::size_t i = 0; i < rows; ++i) {
    if (i % 7919 == 0) s += "\n";
    if (i % 10007 == 0) s += "# note\n";
    if (i == bad_row && bad_row > 0) {
      s += fmt::format("{},{},oops,{},{}\n", i, d(rng), d(rng), d(rng));
      continue;
    }
    s += fmt::format("{},{},{},{},{}{}", i, d(rng), d(rng), d(rng), d(rng), i % 3 ? "\n" : "\r\n");
  }
  return s;
}
}  // namespace

TEST(CsvParallel, SameValuesRowsAndLinesForAnyThreadCount) {
  const auto p = write_tmp("par.csv", parallel_log(220000));
  ASSERT_GT(fs::file_size(p), 10u << 20);
  CsvReadOptions one;
  one.threads = 1;
  const CsvTable ref = read_csv_columns(p, {"d", "a", "time"}, one);
  ASSERT_EQ(ref.rows(), 220000u);
  for (unsigned n : {2u, 3u, 8u}) {
    CsvReadOptions o;
    o.threads = n;
    const CsvTable t = read_csv_columns(p, {"d", "a", "time"}, o);
    ASSERT_EQ(t.rows(), ref.rows()) << n;
    EXPECT_EQ(t.line_of_row, ref.line_of_row) << n;
    for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(t.columns[k], ref.columns[k]) << n << " column " << k;
    for (std::size_t i = 0; i < t.rows(); i += 9973) EXPECT_EQ(t.columns[2][i], static_cast<double>(i));
  }
}

TEST(CsvParallel, ErrorInAWorkersPartNamesItsTrueLine) {
  // The bad cell sits deep in the file (in a later thread's part of some read); the message must
  // be the serial reader's, with the same line number.
  for (std::size_t bad : {150001u, 219999u}) {
    const auto p = write_tmp("parbad.csv", parallel_log(220000, bad));
    CsvReadOptions one, many;
    one.threads = 1;
    many.threads = 4;
    const std::string serial = read_error(p, {"b"}, one);
    ASSERT_NE(serial, "no error");
    EXPECT_NE(serial.find("oops"), std::string::npos) << serial;
    EXPECT_EQ(read_error(p, {"b"}, many), serial) << bad;
    // A column left of the bad one is parsed fine in both.
    EXPECT_EQ(read_error(p, {"a"}, many), "no error");
  }
}

// ---- real logs: empty-named columns and missing values -------------------------------------

namespace {
struct NoteCapture {
  std::vector<std::string> notes;
  NoteCapture() {
    set_csv_note_hook([this](const std::string&, const std::string& n) { notes.push_back(n); });
  }
  ~NoteCapture() { set_csv_note_hook({}); }
  bool has(const std::string& s) const {
    for (const auto& n : notes)
      if (n.find(s) != std::string::npos) return true;
    return false;
  }
};
CsvReadOptions with_policy(NonFinitePolicy p, std::string by = {}, unsigned threads = 1) {
  CsvReadOptions o;
  o.nonfinite = p;
  o.interpolate_by = std::move(by);
  o.threads = threads;
  return o;
}
std::string error_text(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}
}  // namespace

TEST(CsvRealLogs, TrailingEmptyNamedColumnsAreIgnoredWithANote) {
  NoteCapture nc;
  // A spreadsheet export: the header ends in two empty names, rows with or without the fields.
  auto p = write_tmp("r1.csv", "t,x,,\n0,1,,\n1,2\n2,3,\n");
  CsvReader r(p);
  EXPECT_FALSE(r.has_column(""));
  CsvTable t = r.read({"t", "x"});
  ASSERT_EQ(t.rows(), 3u);
  EXPECT_DOUBLE_EQ(t.column("x")[2], 3.0);
  EXPECT_TRUE(nc.has("ignored 2 trailing column(s) with an empty name")) << (nc.notes.empty() ? "" : nc.notes[0]);
  // Still an error: too many fields, or fewer than the named columns.
  EXPECT_NE(error_text([&] { read_csv_columns(write_tmp("r2.csv", "t,x,,\n0,1,,,\n"), {"x"}); }).find("too many"),
            std::string::npos);
  EXPECT_NE(error_text([&] { read_csv_columns(write_tmp("r3.csv", "t,x,,\n0\n"), {"t"}); }).find("1 fields"),
            std::string::npos);
}

TEST(CsvRealLogs, InnerEmptyNamedColumnMustBeBlank) {
  NoteCapture nc;
  CsvTable t = read_csv_columns(write_tmp("r4.csv", "t,,x\n0,,1\n1, ,2\n"), {"x"});
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_DOUBLE_EQ(t.column("x")[1], 2.0);
  EXPECT_TRUE(nc.has("their cells must be blank"));
  const std::string e = error_text([&] { read_csv_columns(write_tmp("r5.csv", "t,,x\n0,,1\n1,7,2\n"), {"x"}); });
  EXPECT_NE(e.find("r5.csv:3:2"), std::string::npos) << e;
  EXPECT_NE(e.find("holds data ('7')"), std::string::npos) << e;
  EXPECT_NE(error_text([&] { CsvReader(write_tmp("r6.csv", ",,\n1,2,3\n")); }).find("every column name"),
            std::string::npos);
}

TEST(CsvRealLogs, MissingValuesAreAnErrorWithLineAndHintByDefault) {
  const std::string e = error_text([&] { read_csv_columns(write_tmp("m1.csv", "a,b\n1,2\n3,nan\n"), {"b"}); });
  EXPECT_NE(e.find("m1.csv:3:2"), std::string::npos) << e;
  EXPECT_NE(e.find("--nan drop"), std::string::npos) << e;
  const std::string e2 = error_text([&] { read_csv_columns(write_tmp("m2.csv", "a,b\n1,\n"), {"b"}); });
  EXPECT_NE(e2.find("empty cell"), std::string::npos) << e2;
  // kAllow keeps NaN but an empty cell stays an error
  CsvTable t = read_csv_columns(write_tmp("m3.csv", "a,b\n1,nan\n"), {"b"}, with_policy(NonFinitePolicy::kAllow));
  EXPECT_TRUE(std::isnan(t.column("b")[0]));
  EXPECT_THROW(read_csv_columns(write_tmp("m4.csv", "a,b\n1,\n"), {"b"}, with_policy(NonFinitePolicy::kAllow)),
               InputError);
}

TEST(CsvRealLogs, DropRemovesRowsAndCountsThem) {
  NoteCapture nc;
  auto p = write_tmp("d1.csv", "t,x,y,z\n0,1,2,oops\n1,,3,0\n2,nan,4,0\n3,4,inf,0\n4,5,6,0\n");
  // z is not read: its bad cell does not matter
  CsvTable t = read_csv_columns(p, {"t", "x", "y"}, with_policy(NonFinitePolicy::kDrop));
  ASSERT_EQ(t.rows(), 2u);
  EXPECT_EQ(t.line_of_row, (std::vector<std::size_t>{2, 6}));
  EXPECT_DOUBLE_EQ(t.column("x")[1], 5.0);
  EXPECT_EQ(t.missing.rows_with_missing, 3u);
  EXPECT_EQ(t.missing.rows_dropped, 3u);
  EXPECT_EQ(t.missing.first_line, 3u);
  EXPECT_TRUE(nc.has("dropped 3 of 5 data rows"));
  // a non-numeric cell is still an error, whatever the policy
  EXPECT_THROW(read_csv_columns(p, {"z"}, with_policy(NonFinitePolicy::kDrop)), InputError);
  // nothing left
  EXPECT_NE(error_text([&] {
              read_csv_columns(write_tmp("d2.csv", "a\nnan\n\n"), {"a"}, with_policy(NonFinitePolicy::kDrop));
            }).find("no data row is left"),
            std::string::npos);
}

TEST(CsvRealLogs, InterpolateIsExactOnALineInTimeAndDropsEdges) {
  // y = 2 t + 1 on jittered time stamps with random gaps: linear interpolation in t recovers it
  // exactly (closed form), in the row index it does not.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(0.5, 1.5);
  std::bernoulli_distribution gap(0.2);
  std::string csv = "time,y\n";
  std::vector<double> tt;
  double t = 0;
  for (int i = 0; i < 400; ++i) {
    t += jitter(rng);
    tt.push_back(t);
    const bool g = i > 0 && i < 399 && gap(rng);
    csv += fmt::format("{},{}\n", t, g ? std::string(i % 2 ? "" : "NaN") : fmt::format("{}", 2 * t + 1));
  }
  const auto p = write_tmp("i1.csv", csv);
  CsvTable a = read_csv_columns(p, {"time", "y"}, with_policy(NonFinitePolicy::kInterpolate, "time"));
  ASSERT_EQ(a.rows(), 400u);
  EXPECT_GT(a.missing.cells_interpolated, 40u);
  EXPECT_EQ(a.missing.rows_dropped, 0u);
  for (std::size_t i = 0; i < a.rows(); ++i) EXPECT_NEAR(a.column("y")[i], 2 * tt[i] + 1, 1e-9 * (2 * tt[i] + 1));
  CsvTable b = read_csv_columns(p, {"time", "y"}, with_policy(NonFinitePolicy::kInterpolate));
  double worst = 0;
  for (std::size_t i = 0; i < b.rows(); ++i) worst = std::max(worst, std::fabs(b.column("y")[i] - (2 * tt[i] + 1)));
  EXPECT_GT(worst, 1e-3);  // the row index is not time on a jittered log
  // edges: no neighbour on one side -> dropped
  CsvTable c = read_csv_columns(write_tmp("i2.csv", "t,x\n0,\n1,1\n2,\n3,3\n4,nan\n"), {"t", "x"},
                                with_policy(NonFinitePolicy::kInterpolate, "t"));
  ASSERT_EQ(c.rows(), 3u);
  EXPECT_DOUBLE_EQ(c.column("x")[1], 2.0);
  EXPECT_EQ(c.missing.rows_dropped, 2u);
  EXPECT_EQ(c.missing.cells_interpolated, 1u);
  EXPECT_EQ(c.line_of_row, (std::vector<std::size_t>{3, 4, 5}));
}

TEST(CsvRealLogs, MissingValuesSameForAnyThreadCount) {
  std::string csv = "t,x,,\n";
  for (int i = 0; i < 200000; ++i) csv += i % 97 == 5 ? fmt::format("{},,,\n", i) : fmt::format("{},{}.25,,\n", i, i);
  const auto p = write_tmp("i3.csv", csv);
  CsvTable a = read_csv_columns(p, {"t", "x"}, with_policy(NonFinitePolicy::kInterpolate, "t", 1));
  CsvTable b = read_csv_columns(p, {"t", "x"}, with_policy(NonFinitePolicy::kInterpolate, "t", 4));
  EXPECT_EQ(a.columns, b.columns);
  EXPECT_EQ(a.line_of_row, b.line_of_row);
  EXPECT_EQ(a.missing.cells_interpolated, b.missing.cells_interpolated);
  EXPECT_EQ(a.missing.cells_interpolated, 2062u);  // rows i = 5 + 97 k < 200000
  EXPECT_DOUBLE_EQ(a.column("x")[5], 5.25);
}

TEST(CsvRealLogs, PolicyNames) {
  NonFinitePolicy p{};
  for (const char* s : {"error", "allow", "drop", "interpolate"}) {
    ASSERT_TRUE(nonfinite_policy_from_string(s, p));
    EXPECT_STREQ(to_string(p), s);
  }
  EXPECT_FALSE(nonfinite_policy_from_string("skip", p));
}
