#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "teletune/core/atomic_file.hpp"
#include "teletune/core/csv.hpp"
#include "teletune/core/error.hpp"
#include "teletune/core/grid.hpp"

using namespace teletune;
namespace fs = std::filesystem;

namespace {
std::string write_tmp(const std::string& name, const std::string& content) {
  fs::path p = fs::temp_directory_path() / ("teletune_test_" + name);
  std::ofstream(p, std::ios::binary) << content;
  return p.string();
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
