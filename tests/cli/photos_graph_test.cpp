// The shipped photos graph end to end through the CLI, CI-sized: the 11
// castle photos downscaled to 384 px are calibrated by COLMAP, the training
// views get dense geometry from the CPU stereo, and the held-out photos are
// rendered and scored. Skips without the shared data.
#include "cli_harness.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace ibrflow::clitest {
namespace {

const fs::path kGraph = fs::path(IBRFLOW_SOURCE_DIR) / "graphs" / "photos.json";
const fs::path kCastle = fs::path(IBRFLOW_SOURCE_DIR) / ".." / "shared" / "data" / "sceaux-castle" / "images";

TEST_F(CliTest, PhotosGraphCalibratesMatchesAndRendersAFolderOfPhotos) {
  if (!fs::is_directory(kCastle)) GTEST_SKIP() << "no " << kCastle << " (the shared data)";
  if (cli_shell("command -v colmap >/dev/null").code != 0) GTEST_SKIP() << "no colmap installed";
  const fs::path photos = dir() / "photos";
  fs::create_directories(photos);
  int n = 0;
  for (const auto& e : fs::directory_iterator(kCastle)) {
    cv::Mat m = cv::imread(e.path().string(), cv::IMREAD_COLOR);
    if (m.empty()) continue;
    cv::resize(m, m, {384, 384 * m.rows / m.cols}, 0, 0, cv::INTER_AREA);
    ASSERT_TRUE(cv::imwrite((photos / e.path().filename()).string(), m));
    ++n;
  }
  ASSERT_EQ(n, 11);
  const json r = run_json(quote(kGraph), "--set images=" + quote(photos) +
                                             " --set max_image_size=384 --set superpixels=300 --set timing_frames=1"
                                             " --set mvs_scale=0.25 --out out");
  ASSERT_EQ(r.at("ok"), true);
  const json report = json::parse(read_text(dir() / "out/report/report/report.json"));
  const json& g = report.at("geometry");
  EXPECT_EQ(g.at("source"), "mvs");
  EXPECT_GT(g.at("points").get<double>(), 5000) << "dense points from 9 views at 96 px";
  EXPECT_GT(g.at("superpixels_with_3_samples").get<double>(), 0.5);
  EXPECT_GT(report.at("preprocess").at("ibr.mvs.patchmatch").at("seconds_per_view").get<double>(), 0);
  for (const char* m : {"Selective", "ULR"}) {
    const double psnr = report.at("methods").at(m).at("psnr").get<double>();
    EXPECT_GT(psnr, 12.0) << m << ": the held-out photos are rendered, not blank";
  }
}

}  // namespace
}  // namespace ibrflow::clitest
