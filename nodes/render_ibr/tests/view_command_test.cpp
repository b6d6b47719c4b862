// `ibrflow view` end to end under a virtual display: the shipped selective
// graph is computed into a fresh cache, a few scripted frames of the render
// node's view (found through the registry) are drawn in a real GLFW window
// and the screenshot must show a rendered street.
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace {

struct Result {
  int code = -1;
  std::string out;
};

Result shell(const std::string& cmd) {
  Result r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), static_cast<int>(buf.size()), p)) r.out += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string display_prefix() {
  if (std::getenv("DISPLAY")) return "";
  if (shell("command -v xvfb-run").code == 0) return "xvfb-run -a -s '-screen 0 640x480x24' ";
  return {};
}

bool can_show() { return std::getenv("DISPLAY") || shell("command -v xvfb-run").code == 0; }

const std::string kBin = IBRFLOW_CLI_BIN;
const std::string kGraph = std::string(IBRFLOW_SOURCE_DIR) + "/graphs/selective_ibr.json";

}  // namespace

TEST(ViewCommand, ScriptedFramesWriteANonBlankScreenshot) {
  if (!can_show()) GTEST_SKIP() << "no DISPLAY and no xvfb-run: cannot open a window";
  ibrflow::test::TempDir t;
  const std::string png = (t / "view.png").string();
  const Result r = shell(
      display_prefix() + kBin + " view " + kGraph + " --cache " + (t / "cache").string() +
      " --set superpixels=300 --set render.views=3 --frames 4 --mode Selective --switch holes=on --screenshot " + png);
  ASSERT_EQ(r.code, 0) << r.out;
  // The window renders with the node's own params, --set included.
  EXPECT_NE(r.out.find("params of node 'render': {"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"views\":3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Selective: 4 frames"), std::string::npos) << r.out;
  const cv::Mat img = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << "no screenshot at " << png;
  EXPECT_EQ(img.cols, 320);
  EXPECT_EQ(img.rows, 240);
  cv::Scalar mean, dev;
  cv::meanStdDev(img, mean, dev);
  EXPECT_GT(dev[0] + dev[1] + dev[2], 30.0) << "the screenshot is (nearly) flat";
  // Most pixels come from the street, not the black clear colour.
  cv::Mat grey;
  cv::extractChannel(img, grey, 1);
  EXPECT_GT(cv::countNonZero(grey > 8), static_cast<int>(0.6 * static_cast<double>(img.total())));
}

TEST(ViewCommand, BadArgumentsAreNamed) {
  const Result r = shell(kBin + " view " + kGraph + " --frames x");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("--frames needs a non-negative integer, got 'x'"), std::string::npos) << r.out;
  const Result m = shell(kBin + " view");
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.out.find("no GRAPH given"), std::string::npos) << m.out;
  const Result s = shell(kBin + " view " + kGraph + " --screenshot a.png");
  EXPECT_NE(s.out.find("--screenshot needs --frames"), std::string::npos) << s.out;
}

TEST(ViewCommand, UnknownNodeOrNodeWithoutAViewIsNamed) {
  ibrflow::test::TempDir t;
  const Result r = shell(kBin + " view " + kGraph + " --cache " + (t / "c").string() + " --node nope --frames 1");
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.out.find("has no node 'nope'"), std::string::npos) << r.out;
  const Result s = shell(kBin + " view " + kGraph + " --cache " + (t / "c").string() + " --node street --frames 1");
  EXPECT_EQ(s.code, 1);
  EXPECT_NE(s.out.find("node 'street' (ibr.scene.synthetic) of graph"), std::string::npos) << s.out;
  EXPECT_NE(s.out.find("has no interactive view"), std::string::npos) << s.out;
}

TEST(ViewCommand, UnknownModeAndSwitchAreNamed) {
  if (!can_show()) GTEST_SKIP() << "no DISPLAY and no xvfb-run: cannot open a window";
  ibrflow::test::TempDir t;
  const std::string base = display_prefix() + kBin + " view " + kGraph + " --cache " + (t / "c").string() +
                           " --set superpixels=300 --frames 1";
  const Result m = shell(base + " --mode Nope");
  EXPECT_EQ(m.code, 1);
  EXPECT_NE(m.out.find("unknown mode 'Nope'"), std::string::npos) << m.out;
  const Result s = shell(base + " --switch nope");
  EXPECT_EQ(s.code, 1);
  EXPECT_NE(s.out.find("unknown switch 'nope'"), std::string::npos) << s.out;
}

// ibr.render.path registers the same view, in the method its params name.
TEST(ViewCommand, ThePathNodeShowsItsMethodWithItsParams) {
  if (!can_show()) GTEST_SKIP() << "no DISPLAY and no xvfb-run: cannot open a window";
  ibrflow::test::TempDir t;
  const std::string graph = std::string(IBRFLOW_SOURCE_DIR) + "/graphs/fly_through.json";
  const Result r = shell(display_prefix() + kBin + " view " + graph + " --cache " + (t / "c").string() +
                         " --set superpixels=150 --set fly.method=PLAN --set fly.views=2 --frames 2");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("params of node 'fly': {"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"views\":2"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PLAN: 2 frames"), std::string::npos) << r.out;
}
