#include "photo_protocol.h"

#include "ibrflow/eval/frame_metrics.h"
#include "ibrflow/eval/seen_counts.h"

#include "ibrflow/image/quality.h"

#include <algorithm>

namespace ibrflow::eval {

double splat_radius(const MetricsOptions& o, int width) {
  return o.splat_px > 0 ? o.splat_px : std::max(2.0, width / 100.0);
}

TrainingViews training_views(const data::Scene& s, const data::Truth& truth, const MetricsOptions& o) {
  TrainingViews t;
  t.cameras = s.cameras;
  for (const auto& c : s.cameras) t.centres.push_back(c.centre());
  for (const auto& p : s.points) t.points.push_back(p.X);
  t.axis = capture_axis(t.centres);
  bool from_truth = false, from_points = false;
  for (const auto& c : s.cameras) {
    const auto tv = std::find_if(truth.views.begin(), truth.views.end(), [&](const data::TruthView& v) {
      return v.name == c.name && !v.depth.empty() && v.depth.cols == c.width && v.depth.rows == c.height;
    });
    if (tv != truth.views.end()) {
      t.depth.push_back(tv->depth);
      from_truth = true;
    } else if (!t.points.empty()) {
      t.depth.push_back(splat_depth(c, t.points, splat_radius(o, c.width)));
      from_points = true;
    } else {
      t.depth.emplace_back();
    }
  }
  t.depth_source = from_truth && from_points ? "truth+points" : from_truth ? "truth" : from_points ? "points" : "none";
  return t;
}

namespace {

std::optional<double> db(const std::optional<image::Psnr>& p) {
  return p ? std::optional<double>(p->db) : std::nullopt;
}

}  // namespace

PhotoFrame measure_photo(const PhotoFrameInputs& in, const MetricsOptions& o) {
  PhotoFrame f;
  f.fit = fit_color(in.image, in.reference, in.coverage, static_cast<std::size_t>(std::max(0, o.color_fit_min_pixels)));
  const cv::Mat fitted = apply_color_fit(in.image, f.fit);
  f.psnr_fit = image::psnr(fitted, in.reference).db;
  f.ssim_fit = image::ssim(fitted, in.reference);
  f.psnr_masked_fit = db(masked_psnr(fitted, in.reference, in.coverage));
  f.ssim_masked_fit = masked_ssim(fitted, in.reference, in.coverage);
  if (!in.training) return f;

  const TrainingViews& t = *in.training;
  const ViewPlacement p = place_view(t.axis, t.centres, in.camera.centre());
  f.interpolated = p.interpolated;
  if (t.axis.valid) f.position = p.position;

  // The pixel's surface: ground truth, else the render's own depth, else the
  // training points splatted into the held-out camera (a real capture has
  // sparse points only; the render's depth is the method's guess).
  cv::Mat depth;
  if (in.truth_depth && !in.truth_depth->empty()) {
    depth = *in.truth_depth;
    f.geometry = "truth";
  } else if (!in.render_depth.empty()) {
    depth = in.render_depth;
    f.geometry = "render";
  } else if (!t.points.empty()) {
    depth = splat_depth(in.camera, t.points, splat_radius(o, in.camera.width));
    f.geometry = "points";
  } else {
    f.geometry = "none";
    return f;
  }
  f.counts = seen_counts(in.camera, depth, t.cameras, t.depth, o.occlusion_tolerance);
  f.geometry_share = geometry_share(f.counts);
  f.seen2_share = share_at_least(f.counts, 2);
  const cv::Mat seen2 = mask_at_least(f.counts, 2);
  f.psnr_seen2 = db(masked_psnr(in.image, in.reference, seen2));
  f.psnr_seen2_fit = db(masked_psnr(fitted, in.reference, seen2));
  return f;
}

}  // namespace ibrflow::eval
