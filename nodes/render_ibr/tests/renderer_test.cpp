// The renderers on constructed planes with ray-cast ground truth.
#include "ibrflow/gl/gl.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/render_ibr/renderer.h"
#include "plane_scene.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <opencv2/imgcodecs.hpp>

using namespace ibrflow;
using render_ibr::PrepareStats;
using render_ibr::Renderer;
using render_ibr::RenderMethod;

namespace {

gl::RenderThread& rt() { return gl::RenderThread::shared(); }

// Four cameras on a line in front of the plane, 0.4 apart.
std::vector<render_ibr::SourceInput> sources(const test::PlaneWorld& w, int label = -2) {
  std::vector<render_ibr::SourceInput> s;
  for (int i = 0; i < 4; ++i) {
    s.push_back(test::make_source(test::camera_at("cam" + std::to_string(i), {-0.6 + 0.4 * i, 0, 0}), w));
    if (label >= -1) test::label_all(s.back(), label);
  }
  return s;
}

struct Result {
  render_ibr::Frame frame;
  render_ibr::FrameStats stats;
  cv::Mat linear;
};

Result render(std::vector<render_ibr::SourceInput> src, const data::Camera& cam, RenderMethod m,
              render_ibr::RenderOptions o = {}, warp::Solver s = warp::Solver::PerFrame,
              const data::TriMesh* mesh = nullptr) {
  return rt().run([&] {
    Renderer r(std::move(src), o, mesh);
    Result out;
    out.stats = r.render(cam, m, s);
    out.frame = r.read();
    out.linear = r.read_linear();
    return out;
  });
}

bool all_finite(const cv::Mat& m) { return cv::checkRange(m); }

int max_diff(const cv::Mat& a, const cv::Mat& b) {
  double mx = 0;
  cv::Mat d;
  cv::absdiff(a, b, d);
  cv::minMaxLoc(d.reshape(1), nullptr, &mx);
  return static_cast<int>(mx);
}

double coverage(const cv::Mat& c) { return cv::countNonZero(c) / static_cast<double>(c.total()); }

}  // namespace

TEST(ChooseViews, NearestFirstAwayFacingDroppedAtMostK) {
  std::vector<data::Camera> cams;
  for (int i = 0; i < 5; ++i) cams.push_back(test::camera_at("c", {0.3 * i, 0, 0}));
  cams[1] = test::camera_at("back", {0.3, 0, 0}, 180);  // faces away
  const data::Camera novel = test::camera_at("n", {0.95, 0, 0}, 10);
  EXPECT_EQ(render_ibr::choose_views(cams, novel, 3), (std::vector<int>{3, 4, 2}));
  EXPECT_EQ(render_ibr::choose_views(cams, novel, 10), (std::vector<int>{3, 4, 2, 0}));
  EXPECT_TRUE(render_ibr::choose_views(cams, test::camera_at("a", {0, 0, 0}, 90.5), 4).size() == 1);
  EXPECT_TRUE(render_ibr::choose_views({}, novel, 4).empty());
}

TEST(Options, OutOfRangeNamed) {
  render_ibr::RenderOptions o;
  o.views = 0;
  EXPECT_THROW(render_ibr::check_options(o), std::invalid_argument);
  o = {};
  o.depth_epsilon = std::nan("");
  try {
    render_ibr::check_options(o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("depth_epsilon"), std::string::npos);
  }
}

TEST(Renderer, SourceCameraReproducesItsImage) {
  const auto w = test::fronto_wall();
  auto src = sources(w);
  const cv::Mat truth = src[1].image.clone();
  const data::Camera cam = src[1].view.camera;
  const Result r = render(std::move(src), cam, RenderMethod::FPLAN);
  EXPECT_EQ(r.stats.views.front(), 1);
  EXPECT_EQ(r.stats.views.size(), 4u);
  EXPECT_EQ(coverage(r.frame.coverage), 1.0);
  const double p = test::psnr(r.frame.image, truth);
  std::printf("[ psnr ] FPLAN own camera: %.2f dB\n", p);
  EXPECT_GT(p, 35);
}

TEST(Renderer, PlanBeatsFplanOnASlantedPlane) {
  const auto w = test::slanted_plane(50);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.15, -0.3}, 8);
  const cv::Mat truth = test::ray_cast(cam, w);
  const Result plan = render(sources(w), cam, RenderMethod::PLAN);
  const Result fplan = render(sources(w), cam, RenderMethod::FPLAN);
  // The similarity term resists foreshortening; a light one lets the samples
  // (exact here) pull the mesh onto the plane's projection.
  render_ibr::RenderOptions light;
  light.warp.shape_weight = 0.05;
  const Result swarp = render(sources(w), cam, RenderMethod::SWARP, light);
  const Result swarp_default = render(sources(w), cam, RenderMethod::SWARP);
  const cv::Mat& cov = plan.frame.coverage;
  const double pp = test::psnr(plan.frame.image, truth, cov), pf = test::psnr(fplan.frame.image, truth, cov),
               ps = test::psnr(swarp.frame.image, truth, cov);
  if (std::getenv("IBRFLOW_TEST_DUMP")) {
    cv::imwrite("/tmp/slanted_truth.png", truth);
    cv::imwrite("/tmp/slanted_plan.png", plan.frame.image);
    cv::imwrite("/tmp/slanted_fplan.png", fplan.frame.image);
    cv::imwrite("/tmp/slanted_swarp.png", swarp.frame.image);
    cv::imwrite("/tmp/slanted_cov.png", cov);
  }
  const double sp = test::psnr(swarp.frame.image, plan.frame.image, cov);
  std::printf(
      "[ psnr ] slanted plane vs truth: PLAN %.2f FPLAN %.2f SWARP(shape 0.05) %.2f "
      "SWARP(shape 1) %.2f dB; SWARP(0.05) vs PLAN %.2f dB\n",
      pp, pf, ps, test::psnr(swarp_default.frame.image, truth, cov), sp);
  EXPECT_GT(pp, 30);
  EXPECT_GT(pp, pf + 3);
  // Since the front of the z-test ignores crack-filling rings FPLAN's
  // error is the slant alone (29.3 dB); the warp follows it.
  EXPECT_GT(ps, pf + 1);
  EXPECT_GT(sp, 32);
  EXPECT_EQ(plan.stats.by_method[1], plan.stats.patches);
  EXPECT_EQ(swarp.stats.by_method[2], swarp.stats.patches);
}

TEST(Renderer, SelectiveWithOneLabelEqualsThatMethod) {
  const auto w = test::slanted_plane(40);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.1, -0.2}, 5);
  const Result plan = render(sources(w), cam, RenderMethod::PLAN);
  const Result sel_plan = render(sources(w, 1), cam, RenderMethod::Selective);
  EXPECT_EQ(max_diff(plan.frame.image, sel_plan.frame.image), 0);
  EXPECT_EQ(sel_plan.stats.by_method[1], sel_plan.stats.patches);
  const Result swarp = render(sources(w), cam, RenderMethod::SWARP);
  const Result sel_swarp = render(sources(w, 2), cam, RenderMethod::Selective);
  EXPECT_EQ(max_diff(swarp.frame.image, sel_swarp.frame.image), 0);
  // Label none draws nothing.
  const Result none = render(sources(w, -1), cam, RenderMethod::Selective);
  EXPECT_EQ(none.stats.patches, 0);
  EXPECT_EQ(coverage(none.frame.coverage), 0.0);
}

TEST(Renderer, ALessTrustedNearerLayerDoesNotHideTheWall) {
  const auto w = test::fronto_wall();
  const data::Camera cam = test::camera_at("novel", {0.0, 0.05, 0});
  auto src = sources(w, 0);
  // View 2 (the nearest) is red, its depths 40 % too near and its labels
  // unsure: it must not become the visible surface over three sure views.
  src[2].image.setTo(cv::Scalar(0, 0, 255));
  for (auto& sp : src[2].view.superpixels) sp.plane.median_depth *= 0.6;
  for (auto& l : src[2].labels) l.probability = 0.3;
  auto src2 = src;
  const Result trusted = render(std::move(src), cam, RenderMethod::Selective);
  render_ibr::RenderOptions o;
  o.front_trust = 0;
  const Result plain = render(std::move(src2), cam, RenderMethod::Selective, o);
  const auto redness = [](const Result& r) {
    const cv::Scalar m = cv::mean(r.frame.image, r.frame.coverage);
    return m[2] - m[1];
  };
  std::printf("[ red ] front_trust 1: %.1f, 0: %.1f\n", redness(trusted), redness(plain));
  EXPECT_GT(redness(plain), 100);  // the near red layer in front, the wall dropped
  EXPECT_LT(redness(trusted), redness(plain) - 50);
  render_ibr::RenderOptions bad;
  bad.front_trust = 1.5;
  EXPECT_THROW(render(sources(w, 0), cam, RenderMethod::Selective, bad), std::invalid_argument);
}

TEST(Renderer, SelectiveProbabilityWeightsBlending) {
  const auto w = test::fronto_wall();
  const data::Camera cam = test::camera_at("novel", {0.0, 0.05, 0});
  auto src = sources(w, 1);
  // View 2 (nearest) painted red: with its probability 0 it must vanish.
  src[2].image.setTo(cv::Scalar(0, 0, 255));
  for (auto& l : src[2].labels) l.probability = 0;
  auto src2 = src;
  const Result with = render(std::move(src), cam, RenderMethod::Selective);
  render_ibr::RenderOptions o;
  o.use_probability = false;
  const Result without = render(std::move(src2), cam, RenderMethod::Selective, o);
  const cv::Scalar m_with = cv::mean(with.frame.image), m_without = cv::mean(without.frame.image);
  EXPECT_GT(m_without[2] - m_without[1], 20);  // red shows
  EXPECT_LT(std::abs(m_with[2] - m_with[1]), 15);
  EXPECT_LT(with.stats.patches, without.stats.patches);
}

TEST(Renderer, LookingAwayGivesAnEmptyFrame) {
  const Result r = render(sources(test::fronto_wall()), test::camera_at("away", {0, 0, 0}, 180), RenderMethod::FPLAN);
  EXPECT_TRUE(r.stats.views.empty());
  EXPECT_EQ(coverage(r.frame.coverage), 0.0);
  EXPECT_TRUE(all_finite(r.linear));
}

TEST(Renderer, HolesAreFilledFiniteAndWithinTheirBorders) {
  const auto w = test::fronto_wall();
  auto src = sources(w);
  // Superpixel 7 (row 1, col 1) has no geometry in any view: a hole.
  for (auto& s : src) s.view.superpixels[7].plane = {};
  const data::Camera cam = src[1].view.camera;
  render_ibr::RenderOptions off;
  off.hole_fill = false;
  off.warp.expand_px = 0;
  off.views = 1;  // the other views see the wall there
  render_ibr::RenderOptions on = off;
  on.hole_fill = true;
  const Result holes = render(src, cam, RenderMethod::FPLAN, off);
  const Result filled = render(src, cam, RenderMethod::FPLAN, on);
  const cv::Rect hole(16 + 2, 16 + 2, 12, 12);
  EXPECT_EQ(cv::countNonZero(holes.frame.coverage(hole)), 0);
  EXPECT_EQ(cv::countNonZero(filled.frame.coverage(hole)), 0);  // coverage is before filling
  EXPECT_TRUE(all_finite(filled.linear));
  EXPECT_EQ(cv::norm(holes.frame.image(hole), cv::NORM_INF), 0);
  double lo = 0, hi = 0;
  cv::Mat border = filled.linear(cv::Rect(14, 14, 20, 20)).clone();
  for (int c = 0; c < 3; ++c) {
    cv::Mat ch, in;
    cv::extractChannel(filled.linear, ch, c);
    cv::minMaxLoc(ch(cv::Rect(0, 0, 48, 48)), &lo, &hi);
    cv::extractChannel(filled.linear(hole), in, c);
    double ilo = 0, ihi = 0;
    cv::minMaxLoc(in, &ilo, &ihi);
    EXPECT_GT(ilo, 0) << c;  // every hole pixel got a colour
    EXPECT_GE(ilo, lo - 1e-4) << c;
    EXPECT_LE(ihi, hi + 1e-4) << c;
  }
}

TEST(Renderer, PerFrameAndPrefactoredSwarpAgree) {
  const auto w = test::slanted_plane(35);
  const data::Camera cam = test::camera_at("novel", {0.15, 0.1, -0.25}, 6);
  const Result a = render(sources(w), cam, RenderMethod::SWARP, {}, warp::Solver::PerFrame);
  const Result b = render(sources(w), cam, RenderMethod::SWARP, {}, warp::Solver::Prefactored);
  EXPECT_LE(max_diff(a.frame.image, b.frame.image), 1);
  EXPECT_GT(a.stats.patches, 0);
}

TEST(Renderer, CameraAtASourceCentreIsFinite) {
  const auto w = test::slanted_plane(30);
  for (double eps : {0.0, 1e-9, 1e-5}) {
    const data::Camera cam = test::camera_at("near", {-0.2 + eps, eps, 0});
    for (auto m : {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP}) {
      const Result r = render(sources(w), cam, m);
      EXPECT_TRUE(all_finite(r.linear)) << eps << " " << to_string(m);
      EXPECT_GT(coverage(r.frame.coverage), 0.9) << eps << " " << to_string(m);
    }
  }
}

TEST(Renderer, RejectsMixedImageSizes) {
  auto src = sources(test::fronto_wall());
  src[2] = test::make_source(test::camera_at("big", {0.2, 0, 0}, 0, 112, 64), test::fronto_wall());
  const std::string msg = rt().run([&] {
    try {
      Renderer r(std::move(src), {});
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string();
  });
  EXPECT_NE(msg.find("'big'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("one size"), std::string::npos) << msg;
}

// A renderer torn down in a host's context leaves nothing current that names
// its objects, so the host's next state restore raises no GL error and a new
// renderer builds in the same context (the editor rebuilding its view).
TEST(Renderer, DestroyedRendererLeavesNoDeletedObjectCurrent) {
  const auto w = test::fronto_wall();
  rt().run([&] {
    {
      Renderer r(sources(w), {});
      r.render(test::camera_at("novel", {0.1, 0, 0}), RenderMethod::SWARP);
    }
    GLint program = -1, vao = -1, fbo = -1;
    glGetIntegerv(GL_CURRENT_PROGRAM, &program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vao);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &fbo);
    EXPECT_EQ(program, 0);
    EXPECT_EQ(vao, 0);
    EXPECT_EQ(fbo, 0);
    glUseProgram(static_cast<GLuint>(program));  // what a state restore does
    EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    render_ibr::RenderOptions o;
    o.views = 3;
    Renderer again(sources(w), o);
    EXPECT_NO_THROW(again.render(test::camera_at("novel", {0.1, 0, 0}), RenderMethod::PLAN));
  });
}

TEST(Renderer, RepeatedFramesAreIdenticalAndTimed) {
  const auto w = test::slanted_plane(40);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.1, -0.2}, 5);
  rt().run([&] {
    Renderer r(sources(w), {});
    const auto s1 = r.render(cam, RenderMethod::SWARP);
    const cv::Mat a = r.read().image;
    const auto s2 = r.render(test::camera_at("other", {0.3, 0, 0}, -5, 64, 48), RenderMethod::PLAN);
    EXPECT_EQ(r.width(), 64);
    const auto s3 = r.render(cam, RenderMethod::SWARP);
    EXPECT_EQ(max_diff(a, r.read().image), 0);
    for (const auto& s : {s1, s2, s3}) {
      EXPECT_GT(s.frame_ms, 0);
      EXPECT_NEAR(s.cpu_ms, s.warp_ms + s.upload_ms + s.submit_ms, 1e-6);
      EXPECT_GE(s.frame_ms, s.cpu_ms);  // synced: the wait for the GL on top
      EXPECT_GT(s.gpu_ms, 0) << "synced frames know their GL time";
      EXPECT_GT(s.warp_ms, 0);
    }
    EXPECT_NE(r.texture(), 0u);
  });
}

// Unsynced frames queue up without a stall; their GPU times come later, one
// per frame in order, and the image is the synced one.
TEST(Renderer, UnsyncedFramesGiveTheirGpuTimesLaterAndTheSameImage) {
  const auto w = test::slanted_plane(40);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.1, -0.2}, 5);
  rt().run([&] {
    Renderer r(sources(w), {});
    r.render(cam, RenderMethod::SWARP);
    const cv::Mat synced = r.read().image;
    r.set_sync(false);
    for (int i = 0; i < 3; ++i) {
      const auto s = r.render(cam, RenderMethod::SWARP);
      EXPECT_EQ(s.gpu_ms, -1) << "not known before take_gpu_ms";
      EXPECT_NEAR(s.frame_ms, s.cpu_ms, 0.5) << "no wait for the GL";
    }
    const std::vector<double> gpu = r.take_gpu_ms();
    ASSERT_EQ(gpu.size(), 3u);
    for (double g : gpu) EXPECT_GT(g, 0);
    EXPECT_TRUE(r.take_gpu_ms().empty());
    EXPECT_EQ(max_diff(synced, r.read().image), 0);
    r.set_sync(true);
    EXPECT_GT(r.render(cam, RenderMethod::SWARP).gpu_ms, 0);
  });
}

TEST(Renderer, PrepareTimesEveryViewsSystemsOnce) {
  const auto w = test::slanted_plane(40);
  rt().run([&] {
    Renderer r(sources(w), {});
    const PrepareStats p = r.prepare(warp::Solver::Prefactored);
    ASSERT_EQ(p.view_ms.size(), static_cast<std::size_t>(r.source_count()));
    EXPECT_GT(p.wall_ms, 0);
    for (double v : p.view_ms) EXPECT_GT(v, 0);
    const PrepareStats again = r.prepare(warp::Solver::Prefactored);
    EXPECT_TRUE(again.view_ms.empty()) << "built once";
  });
}

TEST(Ulr, MeshAndSuperpixelProxiesReproduceThePlane) {
  const auto w = test::slanted_plane(30);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.1, -0.2}, 5);
  const cv::Mat truth = test::ray_cast(cam, w);
  data::TriMesh mesh;  // a big quad on the plane
  for (double a : {-6.0, 6.0})
    for (double b : {-6.0, 6.0}) mesh.vertices.push_back(w.origin + a * w.u + b * w.v);
  mesh.faces = {{0, 1, 3}, {0, 3, 2}};
  render_ibr::RenderOptions o;
  const Result m = render(sources(w), cam, RenderMethod::ULR, o, warp::Solver::PerFrame, &mesh);
  o.proxy = render_ibr::Proxy::Superpixels;
  const Result s = render(sources(w), cam, RenderMethod::ULR, o, warp::Solver::PerFrame, &mesh);
  const Result none = render(sources(w), cam, RenderMethod::ULR);  // no mesh: superpixels
  const double pm = test::psnr(m.frame.image, truth, m.frame.coverage),
               ps = test::psnr(s.frame.image, truth, s.frame.coverage);
  std::printf("[ psnr ] ULR mesh proxy %.2f dB, superpixel proxy %.2f dB\n", pm, ps);
  EXPECT_GT(pm, 30);
  EXPECT_GT(ps, 18);
  EXPECT_EQ(max_diff(s.frame.image, none.frame.image), 0);
  EXPECT_TRUE(all_finite(m.linear));
  EXPECT_GT(coverage(m.frame.coverage), 0.9);
}

// Uncovered pixels with covered ones within 3 px on both sides (row or
// column): cracks, as opposed to the uncovered border of the view.
int cracks(const cv::Mat& cov) {
  auto covered = [&](int x, int y) {
    return x >= 0 && y >= 0 && x < cov.cols && y < cov.rows && cov.at<std::uint8_t>(y, x);
  };
  int n = 0;
  for (int y = 0; y < cov.rows; ++y)
    for (int x = 0; x < cov.cols; ++x) {
      if (covered(x, y)) continue;
      bool l = false, r = false, u = false, d = false;
      for (int k = 1; k <= 3; ++k) {
        l = l || covered(x - k, y);
        r = r || covered(x + k, y);
        u = u || covered(x, y - k);
        d = d || covered(x, y + k);
      }
      n += (l && r) || (u && d);
    }
  return n;
}

TEST(Renderer, RingsFillTheCracksBetweenFrontoParallelSuperpixels) {
  // FPLAN on a slanted plane steps in depth at every superpixel border, so a
  // novel view off the source's line sees cracks; the rings cover them.
  const auto w = test::slanted_plane(50);
  // The depth steps across vertical borders open when the camera moves
  // towards the near side.
  const data::Camera cam = test::camera_at("novel", {-1.2, 0.0, 0.0}, 5);
  auto one = [&] {
    std::vector<render_ibr::SourceInput> s;
    s.push_back(test::make_source(test::camera_at("cam0", {-0.6, 0, 0}), w));
    return s;
  };
  render_ibr::RenderOptions o;
  o.hole_fill = false;
  o.warp.expand_px = 0;
  const Result bare = render(one(), cam, RenderMethod::FPLAN, o);
  o.warp.expand_px = 2;
  const Result ringed = render(one(), cam, RenderMethod::FPLAN, o);
  const int a = cracks(bare.frame.coverage), b = cracks(ringed.frame.coverage);
  std::printf("[ cover ] FPLAN crack pixels: %d without rings, %d with 2 px rings\n", a, b);
  EXPECT_GT(a, 20);
  EXPECT_LT(b, a / 4);
}

TEST(Renderer, LabelOverlayTintsEachSuperpixelWithItsMethodColour) {
  const auto w = test::slanted_plane(40);
  const data::Camera cam = test::camera_at("novel", {0.1, 0.1, -0.2}, 5);
  render_ibr::RenderOptions o;
  o.label_overlay = true;
  const Result plain = render(sources(w, 2), cam, RenderMethod::Selective);
  const Result swarp = render(sources(w, 2), cam, RenderMethod::Selective, o);
  const Result fplan = render(sources(w, 0), cam, RenderMethod::Selective, o);
  const cv::Mat mask = plain.frame.coverage;
  const cv::Scalar p = cv::mean(plain.frame.image, mask), s = cv::mean(swarp.frame.image, mask),
                   f = cv::mean(fplan.frame.image, mask);
  // BGR: SWARP is blue, FPLAN dark red.
  EXPECT_GT(s[0] - s[2], p[0] - p[2] + 40) << s << " vs " << p;
  EXPECT_GT(f[2] - f[0], p[2] - p[0] + 20) << f << " vs " << p;
  // Geometry is untouched: the same pixels are covered.
  EXPECT_EQ(max_diff(plain.frame.coverage, swarp.frame.coverage), 0);
}
