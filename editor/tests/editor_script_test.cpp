// The editor binary under Xvfb: the scripted build of the selective graph from
// an empty canvas, screenshot mode, script errors, and the frame-time report.
// Skipped (with a message) where xvfb-run is not installed.
#include "ibrflow/cache.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/executor.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/graph.h"
#include "ibrflow/registry.h"
#include "ibrflow/validate.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <stb_image.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>

namespace ibrflow::editor {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = IBRFLOW_SOURCE_DIR;
const fs::path kEditor = IBRFLOW_EDITOR_BIN;
const fs::path kArtifacts = IBRFLOW_EDITOR_ARTIFACTS;

struct Proc {
  int code = -1;
  std::string output;  // stdout + stderr
};

std::string quote(const fs::path& p) { return "'" + p.string() + "'"; }

Proc sh(const std::string& cmd) {
  Proc r;
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return r;
  std::array<char, 4096> buf{};
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), f)) r.output.append(buf.data(), n);
  const int st = ::pclose(f);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

bool have_xvfb() { return sh("command -v xvfb-run").code == 0; }

class EditorBinary : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_xvfb())
      GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth): editor window tests skipped";
    fs::create_directories(kArtifacts);
  }
  // The editor under a virtual X server, with its own config and cache folders.
  Proc editor(const std::string& args, const std::string& env = "") const {
    return sh("cd " + quote(tmp_.path()) + " && env XDG_CONFIG_HOME=" + quote(tmp_ / "config") + " " + env +
              " xvfb-run -a -s '-screen 0 1600x900x24' " + quote(kEditor) + " --cache " + quote(tmp_ / "cache") + " " +
              args);
  }
  // The script exits 1 with "FILE:LINE:" and the message.
  void expect_script_fails(const std::string& name, const std::string& text, const std::string& where,
                           const std::string& message) const {
    write_file_atomic(tmp_ / name, text);
    const Proc r = editor("--script " + name);
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find(where), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << r.output;
  }
  test::TempDir tmp_;
};

// The graph as data: object keys unordered (the editor writes nodes in the
// order they were added, the shipped file alphabetically), arrays (links,
// exports) in order, positions left out.
nlohmann::json without_ui(const fs::path& f) {
  nlohmann::json j = nlohmann::json::parse(read_file(f));
  j.erase("ui");
  return j;
}

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  std::array<int, 3> at(int x, int y) const {
    const std::size_t i = (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 3;
    return {rgb[i], rgb[i + 1], rgb[i + 2]};
  }
};

Image load_png(const fs::path& f) {
  Image im;
  int n = 0;
  unsigned char* p = stbi_load(f.string().c_str(), &im.w, &im.h, &n, 3);
  if (!p) throw std::runtime_error("cannot decode " + f.string());
  im.rgb.assign(p, p + static_cast<std::size_t>(im.w) * static_cast<std::size_t>(im.h) * 3);
  stbi_image_free(p);
  return im;
}

double variance(const Image& im) {
  double s = 0, s2 = 0;
  for (unsigned char c : im.rgb) {
    s += c;
    s2 += static_cast<double>(c) * c;
  }
  const double n = static_cast<double>(im.rgb.size());
  return s2 / n - (s / n) * (s / n);
}

// Pixels of the rectangle that differ clearly from its most common colour:
// on a title bar, the letters of the title.
int text_pixels(const Image& im, const json& rect) {
  const int x0 = std::max(0, static_cast<int>(rect[0].get<double>()) + 2);
  const int y0 = std::max(0, static_cast<int>(rect[1].get<double>()) + 2);
  const int x1 = std::min(im.w, static_cast<int>(rect[2].get<double>()) - 2);
  const int y1 = std::min(im.h, static_cast<int>(rect[3].get<double>()) - 2);
  std::map<std::array<int, 3>, int> counts;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) ++counts[im.at(x, y)];
  if (counts.empty()) return 0;
  const auto bg = std::max_element(counts.begin(), counts.end(), [](const auto& a, const auto& b) {
                    return a.second < b.second;
                  })->first;
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const auto c = im.at(x, y);
      if (std::abs(c[0] - bg[0]) + std::abs(c[1] - bg[1]) + std::abs(c[2] - bg[2]) > 120) ++n;
    }
  return n;
}

void expect_screenshot_shows_nodes(const fs::path& png, std::size_t nodes) {
  const Image im = load_png(png);
  EXPECT_EQ(im.w, 1600);
  EXPECT_EQ(im.h, 900);
  EXPECT_GT(variance(im), 50.0) << "screenshot is blank";
  fs::path layout = png;
  layout += ".layout.json";
  const json l = json::parse(read_file(layout));
  ASSERT_EQ(l["nodes"].size(), nodes);
  // A three-letter id ("ulr") at 13 px has fewer letter pixels than a long one.
  for (const auto& [id, n] : l["nodes"].items())
    EXPECT_GT(text_pixels(im, n["title"]), std::min<int>(40, 10 * static_cast<int>(id.size())))
        << "node '" << id << "' has no visible title text";
}

// The IBR view panel's image: a rendered street, not an empty (black) frame
// or the canvas behind it.
void expect_screenshot_shows_ibr_view(const fs::path& png) {
  const Image im = load_png(png);
  fs::path layout = png;
  layout += ".layout.json";
  const json l = json::parse(read_file(layout));
  ASSERT_TRUE(l["panels"].contains("view")) << l.dump(2);
  ASSERT_TRUE(l["panels"].contains("view_image")) << l.dump(2);
  const json& r = l["panels"]["view_image"];
  const int x0 = std::max(0, static_cast<int>(r[0].get<double>())),
            y0 = std::max(0, static_cast<int>(r[1].get<double>()));
  const int x1 = std::min(im.w, static_cast<int>(r[2].get<double>())),
            y1 = std::min(im.h, static_cast<int>(r[3].get<double>()));
  ASSERT_GT(x1 - x0, 100);
  ASSERT_GT(y1 - y0, 75);
  double s = 0, s2 = 0;
  long lit = 0, n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const auto c = im.at(x, y);
      const double g = (c[0] + c[1] + c[2]) / 3.0;
      s += g;
      s2 += g * g;
      lit += g > 20;
      ++n;
    }
  const double mean = s / static_cast<double>(n);
  EXPECT_GT(s2 / static_cast<double>(n) - mean * mean, 200.0) << "the IBR view's image is flat";
  EXPECT_GT(static_cast<double>(lit), 0.8 * static_cast<double>(n)) << "the IBR view covers too little of its image";
}

TEST_F(EditorBinary, ScriptBuildsTheSelectiveGraphFromAnEmptyCanvasRunsAndSavesIt) {
  const fs::path script = kSource / "editor" / "tests" / "scripts" / "selective_ibr.script";
  const Proc r = editor("--script " + quote(script), "OUT=" + quote(kArtifacts));
  ASSERT_EQ(r.code, 0) << r.output;
  const fs::path saved = kArtifacts / "selective_ibr.json";
  const fs::path shipped = kSource / "graphs" / "selective_ibr.json";
  EXPECT_EQ(without_ui(saved).dump(2), without_ui(shipped).dump(2));
  EXPECT_EQ(load_graph_file(saved).exports, (std::vector<std::string>{"labels", "render"}));

  Registry reg;
  reg.load_plugins({IBRFLOW_PLUGIN_DIR}, false);
  Graph g = load_graph_file(saved);
  const Validation v = validate_graph(g, reg);
  EXPECT_TRUE(v.ok()) << v.summary();
  EXPECT_TRUE(fs::exists(tmp_ / "cache" / "ibr.eval.metrics")) << "the run used the given cache";
  expect_screenshot_shows_nodes(kArtifacts / "selective_ibr.png", 8);
  expect_screenshot_shows_ibr_view(kArtifacts / "selective_ibr_view.png");
  EXPECT_FALSE(json::parse(read_file(kArtifacts / "selective_ibr.png.layout.json"))["panels"].contains("view"));
}

// The editor's view of a render node whose params differ from the defaults
// shows what that node renders: the view (from the plugin, through the
// registry) and the node's own frame of one camera agree to >= 40 dB.
TEST_F(EditorBinary, TheViewOfANodeRendersWithTheNodesOwnParams) {
  const fs::path out = kArtifacts / "view_params";
  const fs::path script = kSource / "editor" / "tests" / "scripts" / "view_params.script";
  const Proc r = editor("--script " + quote(script), "OUT=" + quote(out) + " SRC=" + quote(kSource));
  ASSERT_EQ(r.code, 0) << r.output;

  // The node's own render, from the editor's cache: every node a cache hit.
  Registry reg;
  reg.load_plugins({IBRFLOW_PLUGIN_DIR}, false);
  Graph g = load_graph_file(out / "view_params.json");
  EXPECT_EQ(g.find_node("render")->params.value("views", 0), 3) << "the script sets non-default params";
  Cache cache(tmp_ / "cache");
  Executor ex(reg, cache);
  RunOptions o;
  o.targets = {"render"};
  const RunResult res = ex.run(g, o);
  const NodeStats* st = res.find("render");
  ASSERT_TRUE(st && st->error.empty());
  EXPECT_TRUE(st->cache_hit) << "the node's render is the one the editor's run made";
  const data::RendersInfo node = data::read_renders(Artifact::open(st->outputs.at("renders")));
  ASSERT_FALSE(node.frames.empty());
  const cv::Mat& want = node.frames[0].image;  // BGR

  int w = 0, h = 0, c = 0;
  unsigned char* px = stbi_load((out / "view_frame.png").string().c_str(), &w, &h, &c, 3);
  ASSERT_TRUE(px) << "no view frame at " << out / "view_frame.png";
  ASSERT_EQ(w, want.cols);
  ASSERT_EQ(h, want.rows);
  double se = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int k = 0; k < 3; ++k) {
        const double d = double(px[(y * w + x) * 3 + k]) - double(want.at<cv::Vec3b>(y, x)[2 - k]);
        se += d * d;
      }
  stbi_image_free(px);
  const double mse = se / (3.0 * w * h);
  const double psnr = mse > 0 ? 10 * std::log10(255.0 * 255.0 / mse) : 99.0;
  std::printf("view vs node render of camera 0: PSNR %.2f dB\n", psnr);
  EXPECT_GE(psnr, 40.0);
}

TEST_F(EditorBinary, ScreenshotModeOpensAGraphDrawsAndExits) {
  const fs::path out = kArtifacts / "demo_screenshot.png";
  const Proc r = editor(quote(kSource / "graphs" / "selective_preprocess.json") + " --screenshot " + quote(out));
  ASSERT_EQ(r.code, 0) << r.output;
  expect_screenshot_shows_nodes(out, 5);
}

TEST_F(EditorBinary, AFailingScriptActionNamesItsLineAndExitsOne) {
  expect_script_fails("bad.script",
                      "add ibr.scene.synthetic street 0 0\n"
                      "add ibr.geometry.planes planes 300 0\n"
                      "link street.scene -> planes.superpixels\n"
                      "save never.json\n",
                      "bad.script:3:", "incompatible types");
  EXPECT_FALSE(fs::exists(tmp_ / "never.json"));
  // Viewing a render node before its inputs ran names the input without a result.
  expect_script_fails("view.script",
                      "add ibr.scene.synthetic street 0 0\n"
                      "add ibr.render.selective render 300 0\n"
                      "link street.scene -> render.scene\n"
                      "view render\n",
                      "view.script:4:", "input 'scene' (from 'street.scene') has no result yet");
}

TEST_F(EditorBinary, UnknownGraphFileExitsTwo) {
  const Proc r = editor("missing.json --screenshot x.png");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("missing.json"), std::string::npos) << r.output;
}

json layout_of(const fs::path& png) { return json::parse(read_file(fs::path(png) += ".layout.json")); }

// Pixels of a panel within a small distance of `rgb`: a link colour.
long pixels_like(const fs::path& png, std::array<int, 3> rgb, const std::string& panel = "canvas") {
  const Image im = load_png(png);
  const json c = layout_of(png)["panels"].at(panel);
  long n = 0;
  for (int y = static_cast<int>(c[1].get<double>()); y < static_cast<int>(c[3].get<double>()); ++y)
    for (int x = static_cast<int>(c[0].get<double>()); x < static_cast<int>(c[2].get<double>()); ++x) {
      const auto p = im.at(x, y);
      n += std::abs(p[0] - rgb[0]) + std::abs(p[1] - rgb[1]) + std::abs(p[2] - rgb[2]) < 40;
    }
  return n;
}

// The benchmark graph framed whole in 1600x900: zoomed out to about 0.5,
// where titles scaled with the canvas are 6 px tall. With levels of detail
// (the default) every title is drawn at >= 12 px and shows text; without
// them it is not (so the check can fail). Hiding the scene links, which fan
// into most nodes, leaves stubs and fewer red pixels.
TEST_F(EditorBinary, BenchmarkFramedWholeHasReadableTitlesAndSceneLinksCanBeHidden) {
  const fs::path out = kArtifacts / "lod";
  write_file_atomic(tmp_ / "lod.script",
                    "fit\n"
                    "screenshot ${OUT}/benchmark.png\n"
                    "hide_links scene\n"
                    "screenshot ${OUT}/benchmark_no_scene_links.png\n"
                    "show_links scene\n"
                    "bundle on\n"
                    "screenshot ${OUT}/benchmark_bundled.png\n"
                    "bundle off\n"
                    "lod off\n"
                    "screenshot ${OUT}/benchmark_no_lod.png\n"
                    "lod on\n"
                    "zoom 0.3\n"
                    "screenshot ${OUT}/benchmark_blocks.png\n"
                    "quit\n");
  const Proc r = editor(quote(kSource / "graphs" / "benchmark.json") + " --script lod.script", "OUT=" + quote(out));
  ASSERT_EQ(r.code, 0) << r.output;
  const json lod = layout_of(out / "benchmark.png");
  EXPECT_LT(lod["zoom"].get<double>(), 0.7) << "the benchmark no longer needs zooming out to fit";
  for (const char* shot : {"benchmark.png", "benchmark_blocks.png"}) {
    expect_screenshot_shows_nodes(out / shot, 22);
    const json l = layout_of(out / shot);
    for (const auto& [id, n] : l["nodes"].items()) EXPECT_GE(n["title_px"].get<double>(), 12.0) << id << " in " << shot;
  }
  double smallest = 1e9;
  const json no_lod = layout_of(out / "benchmark_no_lod.png");
  for (const auto& [id, n] : no_lod["nodes"].items()) smallest = std::min(smallest, n["title_px"].get<double>());
  EXPECT_LT(smallest, 12.0) << "without levels of detail titles scale with the canvas";

  const json hidden = layout_of(out / "benchmark_no_scene_links.png");
  std::printf("links: %d curves / %d segments; scene hidden: %d curves / %d segments, %d stubs; bundled: %d / %d\n",
              lod["links"]["curves"].get<int>(), lod["links"]["segments"].get<int>(),
              hidden["links"]["curves"].get<int>(), hidden["links"]["segments"].get<int>(),
              hidden["links"]["stubs"].get<int>(),
              layout_of(out / "benchmark_bundled.png")["links"]["curves"].get<int>(),
              layout_of(out / "benchmark_bundled.png")["links"]["segments"].get<int>());
  EXPECT_GE(hidden["links"]["hidden"].get<int>(), 10);
  EXPECT_EQ(hidden["links"]["curves"].get<int>() + hidden["links"]["hidden"].get<int>(),
            lod["links"]["curves"].get<int>());
  EXPECT_LT(hidden["links"]["segments"].get<int>(), lod["links"]["segments"].get<int>());
  EXPECT_GT(hidden["links"]["stubs"].get<int>(), hidden["links"]["hidden"].get<int>()) << "a stub at each end";
  const long red = pixels_like(out / "benchmark.png", {235, 80, 70});
  const long red_hidden = pixels_like(out / "benchmark_no_scene_links.png", {235, 80, 70});
  std::printf("scene-coloured canvas pixels: %ld shown, %ld hidden\n", red, red_hidden);
  EXPECT_LT(red_hidden * 2, red) << "hiding the scene links leaves most of their pixels";
  EXPECT_GT(red_hidden, 0) << "the stubs are drawn";
}

// After a run of a small graph, thumbnails (switched on) show the outputs'
// first images; none before the run, none when switched off.
TEST_F(EditorBinary, ThumbnailsShowTheLastOutputOfARunNode) {
  const fs::path out = kArtifacts / "thumbnails";
  write_file_atomic(tmp_ / "thumbs.script",
                    "new\n"
                    "add ibr.scene.synthetic street 0 0\n"
                    "add ibr.segment.slic slic 260 0\n"
                    "link street.scene -> slic.scene\n"
                    "set slic.count 100\n"
                    "thumbnails on\n"
                    "fit\n"
                    "screenshot ${OUT}/before_run.png\n"
                    "run --set street.views=10 --set street.heldout_every=5 --set street.width=160 "
                    "--set street.height=120\n"
                    "wait 300\n"
                    "wait_thumbnails 60\n"
                    "fit\n"
                    "screenshot ${OUT}/thumbnails.png\n"
                    "thumbnails off slic\n"
                    "screenshot ${OUT}/slic_off.png\n"
                    "quit\n");
  const Proc r = editor("--script thumbs.script", "OUT=" + quote(out));
  ASSERT_EQ(r.code, 0) << r.output;
  const json before = layout_of(out / "before_run.png");
  ASSERT_EQ(before["nodes"].size(), 2u);
  for (const auto& [id, n] : before["nodes"].items())
    EXPECT_FALSE(n.contains("thumbnail")) << id << ": a thumbnail without a result";
  const json l = layout_of(out / "thumbnails.png");
  const Image im = load_png(out / "thumbnails.png");
  for (const char* id : {"street", "slic"}) {
    ASSERT_TRUE(l["nodes"][id].contains("thumbnail")) << id << " " << l.dump(2);
    const json& t = l["nodes"][id]["thumbnail"];
    const int x0 = static_cast<int>(t[0].get<double>()) + 1, y0 = static_cast<int>(t[1].get<double>()) + 1;
    const int x1 = static_cast<int>(t[2].get<double>()) - 1, y1 = static_cast<int>(t[3].get<double>()) - 1;
    ASSERT_GT(x1 - x0, 60) << id;
    ASSERT_GT(y1 - y0, 40) << id;
    double s = 0, s2 = 0, n = 0;
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const auto c = im.at(x, y);
        const double g = (c[0] + c[1] + c[2]) / 3.0;
        s += g, s2 += g * g, n += 1;
      }
    EXPECT_GT(s2 / n - (s / n) * (s / n), 100.0) << id << "'s thumbnail is flat";
  }
  const json off = layout_of(out / "slic_off.png");
  EXPECT_TRUE(off["nodes"]["street"].contains("thumbnail"));
  EXPECT_FALSE(off["nodes"]["slic"].contains("thumbnail"));
}

// A chain of 50 test nodes in rows of ten.
void write_fifty_node_graph(const fs::path& file) {
  json nodes = json::object(), links = json::array(), ui = json::object();
  for (int i = 0; i < 50; ++i) {
    const std::string id = "n" + std::to_string(i);
    nodes[id] = i == 0 ? json{{"type", "test.const"}, {"version", 1}} : json{{"type", "test.add"}, {"version", 2}};
    if (i > 0) links.push_back("n" + std::to_string(i - 1) + ".out -> " + id + ".a");
    ui[id] = {{"pos", {(i % 10) * 260, (i / 10) * 160}}};
  }
  write_file_atomic(file, json{{"ibrflow_graph", 1}, {"nodes", nodes}, {"links", links}, {"ui", ui}}.dump(2));
}

// The figure itself is read by hand (see the README), this only checks that
// the report is printed and that the idle canvas is not redrawn.
TEST_F(EditorBinary, FrameTimeReportOnAFiftyNodeGraph) {
  write_fifty_node_graph(tmp_ / "fifty.json");
  const Proc r =
      editor("fifty.json --plugin-dir " + quote(IBRFLOW_TEST_PLUGIN_DIR) + " --frames 40 --report-frame-time");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("frame time: median"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("50 nodes"), std::string::npos) << r.output;
  // The first frames lay the window out (sizes settle); after that nothing changes.
  const auto at = r.output.find("canvas cached, redrawn ");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_LE(std::stoi(r.output.substr(at + 23)), 4) << r.output;
}

// The canvas area of two screenshots agrees (the status bar may say
// "running..." while a cache probe runs in one of them).
void expect_same_canvas(const fs::path& a, const fs::path& b) {
  const Image cached = load_png(a), direct = load_png(b);
  ASSERT_EQ(cached.rgb.size(), direct.rgb.size());
  // The canvas only: the status bar says "running..." while a cache probe runs.
  const json c = json::parse(read_file(fs::path(a) += ".layout.json"))["panels"]["canvas"];
  ASSERT_EQ(c.size(), 4u);
  long differ = 0;
  int x0 = cached.w, y0 = cached.h, x1 = -1, y1 = -1;
  for (int y = static_cast<int>(c[1].get<double>()); y < static_cast<int>(c[3].get<double>()); ++y)
    for (int x = static_cast<int>(c[0].get<double>()); x < static_cast<int>(c[2].get<double>()); ++x) {
      const auto p = cached.at(x, y), q = direct.at(x, y);
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) <= 8) continue;
      ++differ;
      x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
    }
  if (differ >= 50) {
    fs::copy_file(a, kArtifacts / ("cached_" + a.filename().string()), fs::copy_options::overwrite_existing);
    fs::copy_file(b, kArtifacts / ("direct_" + b.filename().string()), fs::copy_options::overwrite_existing);
  }
  EXPECT_LT(differ, 50) << "the cached canvas is stale or drawn elsewhere: " << differ << " pixels differ in [" << x0
                        << ", " << y0 << "] - [" << x1 << ", " << y1 << "] of " << a.filename()
                        << " (kept in test-artifacts/editor as cached_* and direct_*)";
  EXPECT_GT((c[2].get<double>() - c[0].get<double>()) * (c[3].get<double>() - c[1].get<double>()), 500.0 * 500.0);
  EXPECT_GT(variance(cached), 50.0) << "screenshot is blank";
}

// The cached canvas shows what drawing it directly shows, also after edits
// that must invalidate it (a move, a selection, undo).
TEST_F(EditorBinary, CachedCanvasMatchesTheCanvasDrawnEveryFrameAfterEdits) {
  write_fifty_node_graph(tmp_ / "fifty.json");
  write_file_atomic(tmp_ / "edits.script",
                    "frames 3\n"
                    "move n3 40 30\n"
                    "frames 2\n"
                    "move n12 -30 50\n"
                    "frames 2\n"
                    "undo\n"
                    "screenshot ${OUT}/edited.png\n"
                    "select n5 n7\n"
                    "screenshot ${OUT}/selected.png\n"
                    "quit\n");
  const std::string plugins = " --plugin-dir " + quote(IBRFLOW_TEST_PLUGIN_DIR);
  fs::create_directories(tmp_ / "cached");
  fs::create_directories(tmp_ / "direct");
  const Proc a = editor("fifty.json --script edits.script" + plugins, "OUT=" + quote(tmp_ / "cached"));
  ASSERT_EQ(a.code, 0) << a.output;
  const Proc b =
      editor("fifty.json --script edits.script --no-canvas-cache" + plugins, "OUT=" + quote(tmp_ / "direct"));
  ASSERT_EQ(b.code, 0) << b.output;
  // Each shot follows one kind of change only (an edit, then a selection).
  for (const char* shot : {"edited.png", "selected.png"})
    expect_same_canvas(tmp_ / "cached" / shot, tmp_ / "direct" / shot);
}

// The floor's scribbles drawn in the preview over the scene's images: the
// param is set to a file beside the graph, each stroke is saved as drawn, the
// next run uses them (its result is the cache entry a run of the saved graph
// finds) and they change which superpixels are floor.
TEST_F(EditorBinary, ScribblesDrawnInThePreviewReachTheFloorNode) {
  const fs::path out = kArtifacts / "scribbles";
  fs::remove_all(out);
  fs::create_directories(out);
  std::string strokes;
  for (const char* v : {"view_01", "view_03", "view_04"})
    strokes += std::string("stroke ") + v + " other 4,112 80,110 156,112\nstroke " + v + " floor 4,70 40,72\n";
  write_file_atomic(tmp_ / "floor.script",
                    "new\n"
                    "add ibr.scene.synthetic street 0 0\n"
                    "add ibr.segment.slic slic 260 0\n"
                    "add ibr.depth.samples samples 520 0\n"
                    "add ibr.geometry.floor floor 780 0\n"
                    "link street.scene -> slic.scene\n"
                    "link street.scene -> samples.scene\n"
                    "link slic.superpixels -> samples.superpixels\n"
                    "link street.scene -> floor.scene\n"
                    "link slic.superpixels -> floor.superpixels\n"
                    "link samples.depth_samples -> floor.depth_samples\n"
                    "set street.views 10\nset street.heldout_every 5\nset street.width 160\nset street.height 120\n"
                    "set slic.count 100\nset samples.use_mesh false\n"
                    "save ${OUT}/floor.json\n"
                    "run\nwait 300\n"
                    "strokes floor.scribbles\n"
                    "stroke view_00 other 10,10\nundo_stroke view_00\n" +
                        strokes +
                        "screenshot ${OUT}/strokes.png\n"
                        "run\nwait 300\n"
                        "save\nquit\n");
  const Proc r = editor("--script floor.script", "OUT=" + quote(out));
  ASSERT_EQ(r.code, 0) << r.output;

  Graph g = load_graph_file(out / "floor.json");
  EXPECT_EQ(g.find_node("floor")->params.value("scribbles", ""), "floor.floor.scribbles.json");
  const json file = json::parse(read_file(out / "floor.floor.scribbles.json"));
  ASSERT_EQ(file["views"].size(), 3u) << file.dump() << ": view_00's stroke was undone";
  EXPECT_EQ(file["views"]["view_01"][0]["label"], "other");
  EXPECT_EQ(file["views"]["view_01"][1]["points"].size(), 2u);
  EXPECT_GT(pixels_like(out / "strokes.png", {240, 70, 60}, "preview_image"), 20) << "'other' strokes drawn in red";
  EXPECT_GT(pixels_like(out / "strokes.png", {60, 230, 90}, "preview_image"), 5) << "'floor' strokes in green";

  Registry reg;
  reg.load_plugins({IBRFLOW_PLUGIN_DIR}, false);
  Cache cache(tmp_ / "cache");
  Executor ex(reg, cache);
  RunOptions o;
  o.targets = {"floor"};
  auto share = [&](const Graph& graph, bool* hit) {
    const RunResult res = ex.run(graph, o);
    const NodeStats* st = res.find("floor");
    if (!st || !st->error.empty()) throw std::runtime_error(st ? st->error : "no floor node");
    if (hit) *hit = st->cache_hit;
    return Artifact::open(st->outputs.at("metrics")).meta()["floor"]["superpixels"].get<double>();
  };
  bool hit = false;
  const double with = share(g, &hit);
  EXPECT_TRUE(hit) << "the editor's second run computed the floor with the strokes";
  g.find_node("floor")->params.erase("scribbles");
  const double without = share(g, nullptr);
  std::printf("floor share: %.4f with the strokes, %.4f without\n", with, without);
  EXPECT_LT(with, without) << "road held to 'other' is not floor";
}

}  // namespace
}  // namespace ibrflow::editor
