// write_heatmap_png writes a palette PNG (colour type 3) that an independent decoder (OpenCV
// imgcodecs) shows as the viridis colour of every cell's value: each pixel must be exactly
// drn::image::viridis of the cell's level and within 1 per channel of OpenCV's viridis entry
// (cv::applyColorMap, matplotlib's table); the cell-to-pixel geometry is the documented plot layout.
// And `drn process` with its plots loads no OpenCV library (glibc's loader trace, LD_DEBUG=libs).
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "detection_test_util.hpp"
#include "drn/data/capture.hpp"
#include "drn/detection/plots.hpp"
#include "drn/image/raster.hpp"
#include "run_drn.hpp"
#include "test_files.hpp"

namespace drn {
namespace {

namespace fs = std::filesystem;

// The renderer's layout (plot_render.cpp): the map occupies plot_w x plot_h pixels at (left, top).
constexpr int kLeft = 95, kTop = 60, kPlotW = 760, kPlotH = 600;
constexpr int kLevels = 240;  // map levels of the palette (plot_render.hpp, kHeatmapLevels)

// The plot's colour of a viridis entry (drn's table), as OpenCV decodes it (B,G,R).
cv::Vec3b viridis(int entry) {
  const image::Rgb c = image::viridis(entry);
  return {c.b, c.g, c.r};
}

// OpenCV's viridis entry (matplotlib's 8-bit table), B,G,R.
cv::Vec3b opencv_viridis(int entry) {
  static const cv::Mat table = [] {
    cv::Mat ramp(256, 1, CV_8UC1), out;
    for (int i = 0; i < 256; ++i) ramp.at<std::uint8_t>(i, 0) = static_cast<std::uint8_t>(i);
    cv::applyColorMap(ramp, out, cv::COLORMAP_VIRIDIS);
    return out;
  }();
  return table.at<cv::Vec3b>(entry, 0);
}

int channel_difference(cv::Vec3b a, cv::Vec3b b) {
  return std::max({std::abs(a[0] - b[0]), std::abs(a[1] - b[1]), std::abs(a[2] - b[2])});
}

TEST(HeatmapPng, PaletteImageShowsTheColourMapOfEveryCell) {
  // 30 x 38 cells: 20 x 20 pixels each, so a cell's centre pixel is unambiguous.
  const std::size_t rows = 30, cols = 38;
  std::vector<float> v(rows * cols);
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) v[r * cols + c] = -100.0f + 100.0f * static_cast<float>(r * cols + c) / (rows * cols - 1);
  // vmax = 0 dB, the 10th percentile (-90 dB) lies below max - 60 dB: the colour range is [-60, 0] dB.
  HeatmapAxes axes;
  axes.title = "test";
  axes.x_label = "x";
  axes.y_label = "y";
  axes.colorbar_label = "dB";
  axes.dynamic_range_db = 60.0;
  const fs::path path = fs::temp_directory_path() / ("drn_test_heatmap_" + std::to_string(::getpid()) + ".png");
  write_heatmap_png(path, v, rows, cols, axes, {});
  const std::string bytes = test::read_file(path);
  const std::vector<std::uint8_t> png(bytes.begin(), bytes.end());
  fs::remove(path);
  ASSERT_GT(png.size(), 26u);
  EXPECT_EQ(png[25], 3) << "IHDR colour type: palette";
  const cv::Mat img = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c) {
      const double t = std::clamp((v[r * cols + c] - (-60.0)) / 60.0, 0.0, 1.0);
      const int level = static_cast<int>(std::lround((kLevels - 1) * t));
      const int entry = static_cast<int>(std::lround(255.0 * level / (kLevels - 1)));
      const int x = kLeft + static_cast<int>(c) * kPlotW / static_cast<int>(cols) + 10;
      const int y = kTop + static_cast<int>(rows - 1 - r) * kPlotH / static_cast<int>(rows) + 10;  // row 0 at the bottom
      ASSERT_EQ(img.at<cv::Vec3b>(y, x), viridis(entry)) << "cell " << r << ", " << c << " (" << v[r * cols + c] << " dB)";
      ASSERT_LE(channel_difference(img.at<cv::Vec3b>(y, x), opencv_viridis(entry)), 1) << "cell " << r << ", " << c;
    }
  // The colour bar (30 px right of the map, 22 px wide): top to bottom, the kLevels map colours from
  // the highest to the lowest, each a viridis entry, none missing.
  const int bar_x = kLeft + kPlotW + 30 + 11;
  std::vector<cv::Vec3b> seen;
  for (int y = kTop + 1; y < kTop + kPlotH - 1; ++y) {
    const cv::Vec3b px = img.at<cv::Vec3b>(y, bar_x);
    if (seen.empty() || seen.back() != px) seen.push_back(px);
  }
  // (600 rows for 240 levels: 2 or 3 rows each, so the bar's black frame rows hide none; neighbouring
  // viridis entries can be equal, so runs of one colour are compared.)
  std::vector<cv::Vec3b> want;
  for (int level = kLevels - 1; level >= 0; --level) {
    const cv::Vec3b c = viridis(static_cast<int>(std::lround(255.0 * level / (kLevels - 1))));
    if (want.empty() || want.back() != c) want.push_back(c);
  }
  ASSERT_EQ(seen.size(), want.size());
  for (std::size_t i = 0; i < seen.size(); ++i) EXPECT_EQ(seen[i], want[i]) << "bar step " << i;
}

// `drn process` (with its two PNGs) under glibc's loader trace: every shared object it loads, at
// start or by dlopen, is listed ("calling init: PATH"); none may be OpenCV's. The trace must list
// libpng (the PNG encoder's library) and the PNGs must exist, or the check would prove nothing.
TEST(HeatmapPng, DrnProcessLoadsNoOpenCVLibrary) {
  const fs::path dir = test::fresh_test_dir("test_plots_png");
  const fs::path cfg = dir / "radar.cfg";
  std::ofstream(cfg) << test::radar_cfg_text(64, 32, {0, 2, 1});
  test::write_point_target_capture(dir / "capture.npy", load_radar(cfg), {{40, 1.5, 0.3, 0.1, 0}}, 2);
  const fs::path trace = dir / "ld_trace";
  const test::Args args = {"process", (dir / "capture.npy").string(), "--radar", cfg.string(), "--out",
                           (dir / "out").string(), "--fft-plan", "estimate", "--threads", "1"};
  test::RunOptions options;
  options.env = {{"LD_DEBUG", "libs"}, {"LD_DEBUG_OUTPUT", trace.string()}};
  const auto r = test::run_drn(args, options);
  ASSERT_EQ(r.exit_code, 0) << args << "\n" << r.out;
  EXPECT_TRUE(fs::exists(dir / "out" / "range_doppler.png"));
  EXPECT_TRUE(fs::exists(dir / "out" / "range_azimuth.png"));
  // LD_DEBUG_OUTPUT writes one file per process: trace.PID.
  std::string log;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().rfind("ld_trace.", 0) == 0) log += test::read_file(e.path());
  ASSERT_NE(log.find("calling init: "), std::string::npos) << "no loader trace: LD_DEBUG unsupported?";
  ASSERT_NE(log.find("libpng"), std::string::npos) << "the trace does not list libpng, which drn loads";
  std::istringstream lines(log);
  for (std::string line; std::getline(lines, line);)
    EXPECT_EQ(line.find("libopencv"), std::string::npos) << line;
}

}  // namespace
}  // namespace drn
