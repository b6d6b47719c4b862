// The per-view driver of the plane fit: footprints from the label image and
// one fit per superpixel, in parallel.
#include "ibrflow/depth_synthesis/support.h"
#include "ibrflow/planes/plane_fit.h"

#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace ibrflow::planes {

void PlaneStats::add(const PlaneStats& o) {
  superpixels += o.superpixels;
  valid += o.valid;
  fronto_only += o.fronto_only;
  none += o.none;
  for (std::size_t i = 0; i < rejects.size() && i < o.rejects.size(); ++i) rejects[i] += o.rejects[i];
}

namespace {

Footprint box_footprint(const data::Superpixel& sp) {
  Footprint f;
  f.centroid = sp.centroid;
  const cv::Rect& b = sp.bbox;
  const double x0 = b.x + 0.5, y0 = b.y + 0.5;
  const double x1 = b.x + std::max(b.width, 1) - 0.5, y1 = b.y + std::max(b.height, 1) - 0.5;
  f.hull = {{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};
  f.contour_distance = std::min(
      {f.centroid.x() - b.x, b.x + b.width - f.centroid.x(), f.centroid.y() - b.y, b.y + b.height - f.centroid.y()});
  if (!(f.contour_distance > 0.5)) f.contour_distance = 0.5;
  return f;
}

}  // namespace

std::vector<Footprint> footprints(const data::SuperpixelView& view) {
  const int n = static_cast<int>(view.superpixels.size());
  std::vector<Footprint> out(static_cast<std::size_t>(n));
  if (view.labels.empty()) {
    for (int i = 0; i < n; ++i)
      out[static_cast<std::size_t>(i)] = box_footprint(view.superpixels[static_cast<std::size_t>(i)]);
    return out;
  }
  const depth_synthesis::PixelIndex index(view.labels, n);
  const int W = view.labels.cols, H = view.labels.rows;
  tbb::parallel_for(0, n, [&](int i) {
    Footprint& f = out[static_cast<std::size_t>(i)];
    f.centroid = view.superpixels[static_cast<std::size_t>(i)].centroid;
    std::vector<cv::Point2f> boundary;
    double nearest = std::numeric_limits<double>::infinity();
    for (const int p : index.pixels(i)) {
      const int x = p % W, y = p / W;
      const int* row = view.labels.ptr<int>(y);
      const bool edge = x == 0 || y == 0 || x == W - 1 || y == H - 1 || row[x - 1] != i || row[x + 1] != i ||
                        view.labels.ptr<int>(y - 1)[x] != i || view.labels.ptr<int>(y + 1)[x] != i;
      if (!edge) continue;
      const Eigen::Vector2d c(x + 0.5, y + 0.5);
      boundary.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()));
      nearest = std::min(nearest, (c - f.centroid).norm());
    }
    f.contour_distance = std::isfinite(nearest) ? std::max(nearest, 0.5) : 0.5;
    if (boundary.empty()) return;
    std::vector<cv::Point2f> hull;
    cv::convexHull(boundary, hull);
    for (const auto& h : hull) f.hull.emplace_back(h.x, h.y);
  });
  return out;
}

data::PlaneView estimate_planes(const data::SuperpixelView& view, const data::DepthSampleView& samples,
                                const data::Camera& cam, const PlaneParams& p, PlaneStats* stats) {
  const int n = static_cast<int>(view.superpixels.size());
  const auto groups = depth_synthesis::samples_by_superpixel(samples, n);
  const auto fps = footprints(view);
  const Intrinsics K = Intrinsics::of(cam);
  data::PlaneView out;
  out.name = view.name;
  out.planes.resize(static_cast<std::size_t>(n));
  std::vector<Reject> why(static_cast<std::size_t>(n), Reject::NoSamples);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 32), [&](const tbb::blocked_range<int>& r) {
    std::vector<data::DepthSample> mine;
    for (int i = r.begin(); i < r.end(); ++i) {
      const auto ii = static_cast<std::size_t>(i);
      mine.clear();
      for (const int k : groups[ii]) mine.push_back(samples.samples[static_cast<std::size_t>(k)]);
      const PlaneFit f =
          fit_plane(mine, fps[ii], K, p, depth_synthesis::item_seed(p.seed, view.name, static_cast<std::uint64_t>(i)));
      out.planes[ii] = f.plane;
      why[ii] = f.reject;
    }
  });
  if (stats) {
    PlaneStats s;
    s.superpixels = n;
    for (std::size_t i = 0; i < out.planes.size(); ++i) {
      const int fl = out.planes[i].flags;
      if (fl & data::kPlaneValid)
        ++s.valid;
      else if (fl & data::kFrontoValid)
        ++s.fronto_only;
      else
        ++s.none;
      ++s.rejects[static_cast<std::size_t>(why[i])];
    }
    *stats = s;
  }
  return out;
}

}  // namespace ibrflow::planes
