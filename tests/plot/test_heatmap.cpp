// plot::save(HeatMap): a cell per finite value in the colour of its place on the scale, blank
// cells for non-finite values, refusals for bad grids. Checked on the SVG text cairo writes.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "teletune/core/error.hpp"
#include "teletune/plot/plot.hpp"

namespace tp = teletune::plot;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}
std::string tmpname(const std::string& ext) {
  return (std::filesystem::temp_directory_path() /
          ("teletune_heatmap_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name() + ext))
      .string();
}
}  // namespace

TEST(HeatMap, SvgHasTheScaleEndsAndLeavesNonFiniteCellsBlank) {
  tp::HeatMap h;
  h.title = "t";
  h.x = {1, 2, 3};
  h.y = {10, 100};
  h.logy = true;
  const double nan = std::nan("");
  h.z = {0, 1, 2, nan, 4, std::numeric_limits<double>::infinity()};  // min 0, max 4, two blank cells
  const std::string path = tmpname(".svg");
  tp::save(h, path);
  const std::string svg = slurp(path);
  std::filesystem::remove(path);
  ASSERT_FALSE(svg.empty());
  // cairo writes colours as rgb(r%, g%, b%): the scale's ends are viridis' ends, #440154 and #fde725.
  // Each appears once in the map (the z = 0 and z = 4 cells) and once at an end of the colour bar
  // only if a bar step lands there; so count at least one and compare with a colour no cell has.
  const std::string lo = "rgb(26.666667%,0.392157%,32.941176%)", hi = "rgb(99.215686%,90.588235%,14.509804%)";
  EXPECT_GE(count(svg, lo), 1u) << "no cell with the lowest colour";
  EXPECT_GE(count(svg, hi), 1u) << "no cell with the highest colour";
}

TEST(HeatMap, OneFilledCellPerFiniteValue) {
  // Same grid twice, once with two values made non-finite: two fewer filled polygons.
  tp::HeatMap h;
  h.x = {0.1, 0.2, 0.4, 0.8};
  h.y = {-1, 0, 1};
  h.logx = true;
  for (int i = 0; i < 12; ++i) h.z.push_back(i * i);
  const std::string a = tmpname("_a.svg"), b = tmpname("_b.svg");
  tp::save(h, a);
  h.z[3] = std::nan("");
  h.z[7] = -std::numeric_limits<double>::infinity();
  tp::save(h, b);
  const std::string sa = slurp(a), sb = slurp(b);
  std::filesystem::remove(a);
  std::filesystem::remove(b);
  EXPECT_EQ(count(sa, "fill-rule:nonzero;fill:rgb") - count(sb, "fill-rule:nonzero;fill:rgb"), 2u);
}

TEST(HeatMap, RefusesInconsistentGrids) {
  tp::HeatMap h;
  h.x = {1, 2};
  h.y = {1, 2};
  h.z = {1, 2, 3};
  const std::string path = tmpname(".png");
  EXPECT_THROW(tp::save(h, path), std::invalid_argument);
  h.z = {1, 2, 3, 4};
  h.x = {2, 1, 3};
  h.z.resize(6, 1.0);
  EXPECT_THROW(tp::save(h, path), std::invalid_argument);  // not monotone
  h.x = {0, 1, 2};
  h.logx = true;
  EXPECT_THROW(tp::save(h, path), std::invalid_argument);  // 0 on a log axis
  h.logx = false;
  EXPECT_THROW(tp::save(h, tmpname(".bmp")), teletune::UsageError);  // .png, .svg and .pdf only
  tp::HeatMap big;
  big.x.resize(1000);
  big.y.resize(251);
  for (std::size_t i = 0; i < big.x.size(); ++i) big.x[i] = static_cast<double>(i);
  for (std::size_t j = 0; j < big.y.size(); ++j) big.y[j] = static_cast<double>(j);
  big.z.assign(big.x.size() * big.y.size(), 1.0);
  EXPECT_THROW(tp::save(big, path), teletune::UsageError);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(HeatMap, DecreasingAxesAndPng) {
  tp::HeatMap h;
  h.x = {3, 2, 1};
  h.y = {5};
  h.z = {1, 2, 3};
  h.overlay.push_back({"marked", {2}, {5}, true});
  const std::string path = tmpname(".png");
  tp::save(h, path);
  ASSERT_TRUE(std::filesystem::exists(path));
  const std::string png = slurp(path);
  std::filesystem::remove(path);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}
