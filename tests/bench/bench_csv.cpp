// Speed of the streaming CSV reader (lib/core/src/csv.cpp) in MB/s of file: a generated log of
// 30 columns (time + 29 signals, 9-10 significant digits, ~200 MB) in /tmp, reading 4 columns
// (what `identify actuator` does for one joint) and all 30. The file is written once and kept
// (/tmp/teletune_bench_csv_30x650k.csv); delete it to regenerate.
#include <benchmark/benchmark.h>

#include <charconv>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "teletune/core/csv.hpp"

namespace {

constexpr std::size_t kRows = 650000;
constexpr int kCols = 30;

const std::string& bench_file() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "teletune_bench_csv_30x650k.csv").string();
    std::error_code ec;
    if (std::filesystem::exists(p, ec) && std::filesystem::file_size(p, ec) > 100u << 20) return p;
    const std::string tmp = p + ".part";
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) return p;
    std::string line = "time";
    for (int c = 1; c < kCols; ++c) line.append(",s").append(std::to_string(c));
    line += "\n";
    std::fwrite(line.data(), 1, line.size(), f);
    std::mt19937_64 rng(7);
    std::normal_distribution<double> g(0.0, 3.0);
    char b[64];
    for (std::size_t r = 0; r < kRows; ++r) {
      line.clear();
      auto [e0, ec0] = std::to_chars(b, b + sizeof b, static_cast<double>(r) * 0.004);
      (void)ec0;
      line.append(b, e0);
      for (int c = 1; c < kCols; ++c) {
        auto [e, ec1] = std::to_chars(b, b + sizeof b, g(rng), std::chars_format::general, 9);
        (void)ec1;
        line.push_back(',');
        line.append(b, e);
      }
      line.push_back('\n');
      std::fwrite(line.data(), 1, line.size(), f);
    }
    std::fclose(f);
    std::filesystem::rename(tmp, p, ec);
    return p;
  }();
  return path;
}

void read_columns(benchmark::State& state, int ncols) {
  const std::string& p = bench_file();
  const auto bytes = static_cast<int64_t>(std::filesystem::file_size(p));
  std::vector<std::string> names = {"time"};
  for (int c = 1; c < ncols; ++c) names.push_back(std::string("s").append(std::to_string(c)));
  for (auto _ : state) {
    teletune::CsvTable t = teletune::read_csv_columns(p, names);
    benchmark::DoNotOptimize(t.columns.back().data());
    if (t.rows() != kRows) state.SkipWithError("wrong row count");
  }
  state.SetBytesProcessed(state.iterations() * bytes);
  state.counters["MB/s"] = benchmark::Counter(static_cast<double>(bytes) * 1e-6,
                                              benchmark::Counter::kIsIterationInvariantRate);
}

}  // namespace

static void BM_ReadCsv_4of30(benchmark::State& state) { read_columns(state, 4); }
BENCHMARK(BM_ReadCsv_4of30)->Unit(benchmark::kMillisecond)->UseRealTime();

static void BM_ReadCsv_30of30(benchmark::State& state) { read_columns(state, 30); }
BENCHMARK(BM_ReadCsv_30of30)->Unit(benchmark::kMillisecond)->UseRealTime();
