// The patches a source view gives: a planar quad covers its superpixel's box
// grown by the node's expand_px (not a fixed default), so the knob the
// benchmark sweeps reaches FPLAN and PLAN as it reaches SWARP.
#include "../internal.h"
#include "plane_scene.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

using namespace ibrflow;

namespace {

// Source-image x extent of superpixel `s`'s patch vertices.
double source_width(const render_ibr::detail::ViewPatches& p, int s) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& v : p.vertices)
    if (v.superpixel == s) {
      lo = std::min(lo, static_cast<double>(v.source[0]));
      hi = std::max(hi, static_cast<double>(v.source[0]));
    }
  return hi - lo;
}

}  // namespace

TEST(Patches, PlanarQuadsGrowByTheNodesExpandPx) {
  const auto w = test::fronto_wall();
  const auto src = test::make_source(test::camera_at("cam", {0, 0, 0}), w);
  const data::Camera novel = test::camera_at("novel", {0.05, 0, 0});
  for (auto method : {render_ibr::RenderMethod::FPLAN, render_ibr::RenderMethod::PLAN}) {
    render_ibr::RenderOptions tight, wide;
    tight.warp.expand_px = 0;
    wide.warp.expand_px = 4;
    const auto a = render_ibr::detail::build_patches(src, nullptr, method, novel, tight);
    const auto b = render_ibr::detail::build_patches(src, nullptr, method, novel, wide);
    ASSERT_GT(a.patches, 0);
    ASSERT_EQ(a.patches, b.patches);
    const double wa = source_width(a, 0), wb = source_width(b, 0);
    // The box grows by expand_px on each side; the source coordinates are in
    // the source image's pixels or a fixed multiple of them.
    EXPECT_GT(wb, wa) << render_ibr::to_string(method);
    EXPECT_GT(wa, 0) << render_ibr::to_string(method);
  }
}
