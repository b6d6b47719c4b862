// CPU helpers of the renderer: names, option checks and view selection.
#include "ibrflow/render_ibr/renderer.h"
#include "internal.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace ibrflow::render_ibr {

std::string_view to_string(RenderMethod m) {
  switch (m) {
    case RenderMethod::FPLAN:
      return "FPLAN";
    case RenderMethod::PLAN:
      return "PLAN";
    case RenderMethod::SWARP:
      return "SWARP";
    case RenderMethod::Selective:
      return "Selective";
    case RenderMethod::ULR:
      return "ULR";
  }
  return "?";
}

std::optional<RenderMethod> render_method_from_string(std::string_view s) {
  for (auto m :
       {RenderMethod::FPLAN, RenderMethod::PLAN, RenderMethod::SWARP, RenderMethod::Selective, RenderMethod::ULR})
    if (s == to_string(m)) return m;
  return std::nullopt;
}

bool uses_solver(RenderMethod m) { return m == RenderMethod::SWARP || m == RenderMethod::Selective; }

namespace {

void require(bool ok, const std::string& what, double value, const std::string& range) {
  if (!ok)
    throw std::invalid_argument("render option " + what + " = " + std::to_string(value) + " is outside " + range);
}

}  // namespace

void check_options(const RenderOptions& o) {
  require(o.views >= 1 && o.views <= detail::kMaxViews, "views", o.views, "1.." + std::to_string(detail::kMaxViews));
  require(o.warp.grid >= 2 && o.warp.grid <= 64, "grid", o.warp.grid, "2..64");
  require(std::isfinite(o.warp.expand_px) && o.warp.expand_px >= 0 && o.warp.expand_px <= 8, "expand_px",
          o.warp.expand_px, "0..8 px");
  require(std::isfinite(o.ring_weight) && o.ring_weight >= 0 && o.ring_weight <= 1, "ring_weight", o.ring_weight,
          "0..1");
  require(std::isfinite(o.ring_depth_push) && o.ring_depth_push >= 0 && o.ring_depth_push <= 1, "ring_depth_push",
          o.ring_depth_push, "0..1");
  require(std::isfinite(o.synthetic_blend) && o.synthetic_blend >= 0 && o.synthetic_blend <= 1, "synthetic_blend",
          o.synthetic_blend, "0..1");
  require(std::isfinite(o.depth_epsilon) && o.depth_epsilon >= 0 && o.depth_epsilon <= 100, "depth_epsilon",
          o.depth_epsilon, "0..100");
  require(std::isfinite(o.front_trust) && o.front_trust >= 0 && o.front_trust <= 1, "front_trust", o.front_trust,
          "0..1");
}

std::vector<int> choose_views(const std::vector<data::Camera>& sources, const data::Camera& novel, int k) {
  const Eigen::Vector3d dir = novel.R.row(2).transpose();  // viewing direction in world
  const Eigen::Vector3d c = novel.centre();
  std::vector<int> ok;
  std::vector<double> dist(sources.size(), 0);
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const Eigen::Vector3d d = sources[i].R.row(2).transpose();
    const double dot = d.dot(dir);
    const double dd = (sources[i].centre() - c).norm();
    if (!(dot > 0) || !std::isfinite(dd)) continue;
    dist[i] = dd;
    ok.push_back(static_cast<int>(i));
  }
  std::stable_sort(ok.begin(), ok.end(),
                   [&](int a, int b) { return dist[static_cast<std::size_t>(a)] < dist[static_cast<std::size_t>(b)]; });
  if (k < 0) k = 0;
  if (static_cast<int>(ok.size()) > k) ok.resize(static_cast<std::size_t>(k));
  return ok;
}

}  // namespace ibrflow::render_ibr
