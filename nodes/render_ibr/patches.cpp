// CPU side of a frame: every superpixel's patch in the novel camera with its
// method. This is where SWARP pays its per-frame least-squares solves.
#include "internal.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace ibrflow::render_ibr::detail {

std::optional<warp::Method> method_of(const SourceInput& src, int s, RenderMethod method) {
  switch (method) {
    case RenderMethod::FPLAN:
      return warp::Method::FPLAN;
    case RenderMethod::PLAN:
      return warp::Method::PLAN;
    case RenderMethod::SWARP:
      return warp::Method::SWARP;
    case RenderMethod::ULR:
      return warp::Method::FPLAN;  // the superpixel proxy
    case RenderMethod::Selective:
      break;
  }
  if (s < 0 || s >= static_cast<int>(src.labels.size())) return std::nullopt;
  const int label = src.labels[static_cast<std::size_t>(s)].label;
  if (label < 0 || label >= warp::kMethods) return std::nullopt;
  return static_cast<warp::Method>(label);
}

double superpixel_weight(const SourceInput& src, int s, RenderMethod method, const RenderOptions& o) {
  double w = 1;
  const auto& sp = src.view.superpixels[static_cast<std::size_t>(s)];
  // Hallucinated depth is the least trusted: where a real surface from
  // another view overlaps it, the real one should dominate.
  if (sp.plane.flags & data::kDepthSynthetic) w *= o.synthetic_blend;
  if (method == RenderMethod::Selective && o.use_probability) {
    const double p = src.labels[static_cast<std::size_t>(s)].probability;
    w *= std::isfinite(p) ? std::clamp(p, 0.0, 1.0) : 0.0;
  }
  return std::isfinite(w) && w > 0 ? w : 0;
}

namespace {

bool finite(const warp::PatchVertex& v) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(v.target[static_cast<std::size_t>(i)]) || !std::isfinite(v.source[static_cast<std::size_t>(i)]))
      return false;
  return true;
}

// Two triangles per grid cell, as Patch documents, unrolled for glDrawArrays.
void triangulate(const warp::Patch& p, float weight, std::vector<DrawVertex>& out) {
  const int g = p.grid;
  if (g < 2 || static_cast<int>(p.vertices.size()) != g * g) return;
  for (const auto& v : p.vertices)
    if (!finite(v)) return;
  auto put = [&](int i) {
    const auto& v = p.vertices[static_cast<std::size_t>(i)];
    out.push_back({{v.target[0], v.target[1], v.target[2]},
                   {v.source[0], v.source[1], v.source[2]},
                   weight,
                   p.superpixel,
                   static_cast<std::int32_t>(p.method)});
  };
  out.reserve(out.size() + static_cast<std::size_t>(6 * (g - 1) * (g - 1)));
  for (int r = 0; r + 1 < g; ++r)
    for (int c = 0; c + 1 < g; ++c) {
      const int i = r * g + c;
      for (int k : {i, i + 1, i + g, i + 1, i + g + 1, i + g}) put(k);
    }
}

}  // namespace

ViewPatches build_patches(const SourceInput& src, const std::vector<warp::SwarpSystem>* swarp, RenderMethod method,
                          const data::Camera& novel, const RenderOptions& o) {
  const int n = static_cast<int>(src.view.superpixels.size());
  // One vector per superpixel keeps the draw order (and so depth-test ties)
  // the same whatever the thread schedule.
  std::vector<std::vector<DrawVertex>> per(static_cast<std::size_t>(n));
  std::vector<signed char> drawn(static_cast<std::size_t>(n), -1);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 16), [&](const tbb::blocked_range<int>& r) {
    for (int s = r.begin(); s != r.end(); ++s) {
      const auto m = method_of(src, s, method);
      if (!m) continue;
      const double w = superpixel_weight(src, s, method, o);
      if (w <= 0) continue;
      const warp::SwarpSystem* sys = nullptr;
      if (*m == warp::Method::SWARP) {
        if (!swarp || s >= static_cast<int>(swarp->size())) continue;
        sys = &(*swarp)[static_cast<std::size_t>(s)];
        if (!sys->valid()) continue;
      }
      const warp::SuperpixelMap map = warp::map_superpixel(src.view, s, *m, novel, sys, o.warp.expand_px);
      if (!map.valid()) continue;
      auto& out = per[static_cast<std::size_t>(s)];
      triangulate(map.patch(), static_cast<float>(w), out);
      if (!out.empty()) drawn[static_cast<std::size_t>(s)] = static_cast<signed char>(*m);
    }
  });
  ViewPatches vp;
  std::size_t total = 0;
  for (const auto& v : per) total += v.size();
  vp.vertices.reserve(total);
  for (int s = 0; s < n; ++s) {
    const auto& v = per[static_cast<std::size_t>(s)];
    vp.vertices.insert(vp.vertices.end(), v.begin(), v.end());
    const int m = drawn[static_cast<std::size_t>(s)];
    if (m < 0) {
      ++vp.skipped;
    } else {
      ++vp.patches;
      ++vp.by_method[static_cast<std::size_t>(m)];
    }
  }
  return vp;
}

}  // namespace ibrflow::render_ibr::detail
