// plot::save(Figure) in each format and each kind of content, the number formatter and the
// format-by-extension check. Files are checked by their magic bytes and size; fills by the colour
// cairo writes into the SVG text.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>

#include "teletune/core/error.hpp"
#include "teletune/plot/format.hpp"
#include "teletune/plot/plot.hpp"

namespace tp = teletune::plot;

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}
std::string tmpname(const std::string& tag, const std::string& ext) {
  return (std::filesystem::temp_directory_path() /
          ("teletune_plot_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name() + "_" + tag + ext))
      .string();
}
// Writes, reads back and removes.
std::string render(const tp::Figure& f, const std::string& ext, const std::string& tag = "f") {
  const std::string path = tmpname(tag, ext);
  tp::save(f, path);
  std::string s = slurp(path);
  std::filesystem::remove(path);
  return s;
}
bool has_magic(const std::string& file, const std::string& ext) {
  if (ext == ".png") return file.rfind(std::string("\x89PNG\r\n\x1a\n", 8), 0) == 0;
  if (ext == ".pdf") return file.rfind("%PDF-", 0) == 0;
  return file.rfind("<?xml", 0) == 0 && file.find("<svg") != std::string::npos;
}

std::vector<double> linspace(double a, double b, int n) {
  std::vector<double> v(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) v[static_cast<std::size_t>(i)] = a + (b - a) * i / (n - 1);
  return v;
}

// One panel of every element: a band, a span, data points, a thin model line, markers, limits.
tp::Figure everything() {
  tp::Panel p;
  p.title = "G(s) = 1/(s+1), d = " + tp::format_number(0.1 + 0.2);
  p.xlabel = "w [rad/s]";
  p.ylabel = "|G| [dB]";
  p.logx = true;
  const auto w = linspace(0.1, 100, 60);
  std::vector<double> mag, lo, hi;
  for (double x : w) {
    mag.push_back(-10 * std::log10(1 + x * x));
    lo.push_back(mag.back() - 1);
    hi.push_back(mag.back() + 1);
  }
  p.bands.push_back({"99 % band", w, lo, hi, 3});  // red
  p.spans.push_back({0.1, 1.0, "stable band", 4});
  p.series.push_back({"data", w, mag, true});
  p.series.push_back({"model", w, mag, false, false, 3, 1.0});
  p.markers.push_back({1.0, -3.0103, "-3 dB: 1 rad/s", true});
  p.hlines.push_back(-3.0103);
  tp::Panel q;  // a linear panel with a zoom and the legend elsewhere
  q.title = "zoom";
  q.xlabel = "qd [rad/s]";
  q.ylabel = "tau [N m]";
  q.series.push_back({"residual", linspace(-1, 1, 41), linspace(-0.3, 0.3, 41), true});
  q.xlim = std::make_pair(-0.5, 0.5);
  q.legend = tp::LegendPosition::kBottomRight;
  tp::Figure f;
  f.title = "verdict: stable";
  f.panels = {p, q};
  f.columns = 2;
  return f;
}
}  // namespace

TEST(FormatNumber, RemovesFloatNoiseAndKeepsSignificantDigits) {
  EXPECT_EQ(tp::format_number(0.1 + 0.2), "0.3");
  EXPECT_EQ(tp::format_number(0.30000000000000004), "0.3");
  EXPECT_EQ(tp::format_number(1234.5), "1234.5");
  EXPECT_EQ(tp::format_number(2000000), "2e6");
  EXPECT_EQ(tp::format_number(1e-5), "1e-5");
  EXPECT_EQ(tp::format_number(-2.5e-12), "-2.5e-12");
  EXPECT_EQ(tp::format_number(1.0 / 3.0), "0.333333");
  EXPECT_EQ(tp::format_number(1.0 / 3.0, 3), "0.333");
  EXPECT_EQ(tp::format_number(100), "100");
  EXPECT_EQ(tp::format_number(-0.0), "0");
  EXPECT_EQ(tp::format_number(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(tp::format_number(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(tp::format_number(std::nan("")), "nan");
  EXPECT_EQ(tp::format_number(1e300), "1e300");
}

TEST(FormatNumber, RoundTripsAtTheRequestedDigits) {
  // Seeded values over many decades: the text parses back within half a unit in the last digit.
  std::uint64_t s = 12345;
  for (int i = 0; i < 2000; ++i) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    const double m = static_cast<double>(s >> 11) / 9007199254740992.0;  // [0, 1)
    const double v = (i % 2 ? -1 : 1) * (1 + 9 * m) * std::pow(10.0, (i % 41) - 20);
    for (int d : {3, 6, 12}) {
      const std::string t = tp::format_number(v, d);
      EXPECT_LE(std::abs(std::stod(t) - v), 0.5 * std::pow(10.0, 1 - d) * std::abs(v) * (1 + 1e-12)) << t;
      EXPECT_EQ(t.find("e+"), std::string::npos) << t;
      EXPECT_EQ(t.find("e-0"), std::string::npos) << t;
    }
  }
}

// A figure title that does not fit the page: scaled down, then split in two lines at the space
// nearest the middle (the simulate plots' verdict + description ran off both edges).
TEST(TitleLayout, FitsShrinksThenSplits) {
  using teletune::plot::layout_title;
  const double ch = 4.0, W = 200.0;  // 4 mm characters (3 mm wide), 200 mm page: 64 characters fit
  const double cw = 0.75 * ch, avail = 0.96 * W;
  const std::string short_t(40, 'a');
  auto t = layout_title(short_t, ch, W);
  ASSERT_EQ(t.lines.size(), 1u);
  EXPECT_EQ(t.lines[0], short_t);
  EXPECT_EQ(t.scale, 1.0);
  // 80 characters: scale 192 / (80 * 3) = 0.8 >= 0.65, one line.
  const std::string mid = std::string(39, 'b') + " " + std::string(40, 'c');
  t = layout_title(mid, ch, W);
  ASSERT_EQ(t.lines.size(), 1u);
  EXPECT_NEAR(t.scale, 0.8, 1e-12);
  EXPECT_LE(t.lines[0].size() * cw * t.scale, avail + 1e-9);
  // 160 characters with spaces: one line would need 0.4 < 0.65, so two lines, split at the space
  // nearest the middle (index 79, not the one at 20), each fitting at the scale returned.
  std::string longt = std::string(20, 'd') + " " + std::string(58, 'e') + " " + std::string(80, 'f');
  ASSERT_EQ(longt.size(), 160u);
  t = layout_title(longt, ch, W);
  ASSERT_EQ(t.lines.size(), 2u);
  EXPECT_EQ(t.lines[0], std::string(20, 'd') + " " + std::string(58, 'e'));
  EXPECT_EQ(t.lines[1], std::string(80, 'f'));
  EXPECT_NEAR(t.scale, 0.8, 1e-12);  // the longer line, 80 characters, at 192 / 240
  for (const auto& l : t.lines) EXPECT_LE(l.size() * cw * t.scale, avail + 1e-9);
  // No space to split at: one line, shrunk down to the floor 0.4.
  t = layout_title(std::string(400, 'g'), ch, W);
  ASSERT_EQ(t.lines.size(), 1u);
  EXPECT_EQ(t.scale, 0.4);
  // Degenerate sizes leave the title as it is.
  t = layout_title(mid, 0.0, W);
  EXPECT_EQ(t.scale, 1.0);
}

TEST(FileFormat, ByExtensionAnyCase) {
  EXPECT_EQ(tp::format_of("a.png"), tp::FileFormat::kPng);
  EXPECT_EQ(tp::format_of("dir.x/a.SVG"), tp::FileFormat::kSvg);
  EXPECT_EQ(tp::format_of("a.Pdf"), tp::FileFormat::kPdf);
  for (const char* bad : {"a.bmp", "a", "a.png.gz", "pdf"}) {
    try {
      tp::format_of(bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const teletune::UsageError& e) {
      EXPECT_EQ(e.code(), teletune::ExitCode::kBadCommandLine);
      EXPECT_NE(std::string(e.what()).find("unknown plot format"), std::string::npos) << e.what();
    }
  }
}

TEST(Save, UnknownExtensionIsRefusedAndWritesNothing) {
  const std::string path = tmpname("x", ".gif");
  EXPECT_THROW(tp::save(everything(), path), teletune::UsageError);
  tp::HeatMap h;
  h.x = {1, 2};
  h.y = {1, 2};
  h.z = {1, 2, 3, 4};
  EXPECT_THROW(tp::save(h, path), teletune::UsageError);
  EXPECT_FALSE(std::filesystem::exists(path));
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
    EXPECT_EQ(e.path().string().rfind(path, 0), std::string::npos) << "temporary left: " << e.path();
}

TEST(Save, EveryFormatWritesAValidNonTrivialFile) {
  for (const std::string ext : {".png", ".svg", ".pdf"}) {
    const std::string file = render(everything(), ext);
    EXPECT_TRUE(has_magic(file, ext)) << ext;
    EXPECT_GT(file.size(), 5000u) << ext;  // an empty cairo page is ~1 KB (PNG) or less
    tp::Figure blank;
    blank.panels.resize(1);
    const std::string empty = render(blank, ext, "blank");
    EXPECT_TRUE(has_magic(empty, ext)) << ext;
    EXPECT_GT(file.size(), empty.size()) << ext << ": the full figure is no larger than an empty one";
  }
}

TEST(Save, HeatMapAndNyquistInEveryFormat) {
  tp::HeatMap h;
  h.title = "w2";
  h.x = linspace(1, 10, 12);
  h.y = linspace(0.01, 0.1, 9);
  for (std::size_t i = 0; i < h.x.size() * h.y.size(); ++i) h.z.push_back(static_cast<double>(i % 17));
  h.markers.push_back({5, 0.05, "d*"});
  tp::Panel n;  // a Nyquist plot: equal axes, a circle
  n.equal_aspect = true;
  std::vector<double> re, im;
  for (double t : linspace(0, 6.283, 200)) {
    re.push_back(3 + std::cos(t));
    im.push_back(std::sin(t));
  }
  n.series.push_back({"Zt", re, im});
  tp::Figure f;
  f.panels = {n};
  for (const std::string ext : {".png", ".svg", ".pdf"}) {
    const std::string path = tmpname("h", ext);
    tp::save(h, path);
    const std::string file = slurp(path);
    std::filesystem::remove(path);
    EXPECT_TRUE(has_magic(file, ext)) << ext;
    EXPECT_GT(file.size(), 5000u) << ext;
    const std::string ny = render(f, ext, "n");
    EXPECT_TRUE(has_magic(ny, ext)) << ext;
    EXPECT_GT(ny.size(), 3000u) << ext;
  }
}

TEST(Save, SpansAndBandsAreFilledInTheirLightenedColour) {
  // cairo's SVG gives colours as rgb(r%, g%, b%). Green (44, 160, 44) lightened by 72 % toward white
  // is (195, 228, 195); red (214, 39, 40) is (243, 194, 194).
  const std::string green = "rgb(76.470588%,89.411765%,76.470588%)", red = "rgb(95.294118%,76.078431%,76.078431%)";
  const std::string with = render(everything(), ".svg");
  EXPECT_GE(count(with, green), 1u);
  EXPECT_GE(count(with, red), 1u);
  tp::Figure f = everything();
  f.panels[0].spans.clear();
  f.panels[0].bands.clear();
  const std::string without = render(f, ".svg", "without");
  EXPECT_EQ(count(without, green), 0u);
  EXPECT_EQ(count(without, red), 0u);
}

TEST(Save, SharedLegendDrawsOneLegend) {
  // Four panels with the same series: a shared legend leaves three legend boxes (and their text) out.
  tp::Panel p;
  p.series.push_back({"master position, a long legend text", linspace(0, 1, 20), linspace(0, 1, 20)});
  p.series.push_back({"slave position, another long legend text", linspace(0, 1, 20), linspace(1, 0, 20)});
  tp::Figure f;
  f.panels = {p, p, p, p};
  f.columns = 2;
  const std::string each = render(f, ".svg", "each");
  f.shared_legend = true;
  const std::string one = render(f, ".svg", "one");
  EXPECT_LT(one.size() + 1000, each.size());
}

TEST(Save, RefusesBadFigures) {
  tp::Figure f;
  EXPECT_THROW(tp::save(f, tmpname("e", ".png")), teletune::UsageError);  // no panels
  f.panels.resize(1);
  f.columns = 0;
  EXPECT_THROW(tp::save(f, tmpname("c", ".png")), std::invalid_argument);
  f.columns = 1;
  f.panels[0].xlim = std::make_pair(1.0, 1.0);
  EXPECT_THROW(tp::save(f, tmpname("l", ".png")), std::invalid_argument);
}
