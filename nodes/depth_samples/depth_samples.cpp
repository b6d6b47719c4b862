#include "ibrflow/depth_samples/depth_samples.h"

#include <algorithm>
#include <cmath>

namespace ibrflow::depth_samples {

std::optional<Visibility> visibility_from_string(std::string_view s) {
  if (s == "track") return Visibility::Track;
  if (s == "project_all") return Visibility::ProjectAll;
  return std::nullopt;
}

std::vector<std::vector<int>> points_per_view(const data::Scene& scene, Visibility v) {
  const int views = static_cast<int>(scene.cameras.size());
  const int points = static_cast<int>(scene.points.size());
  std::vector<std::vector<int>> out(static_cast<std::size_t>(views));
  if (v == Visibility::ProjectAll) {
    for (auto& list : out) {
      list.resize(static_cast<std::size_t>(points));
      for (int i = 0; i < points; ++i) list[static_cast<std::size_t>(i)] = i;
    }
    return out;
  }
  for (int i = 0; i < points; ++i)
    for (const auto& o : scene.points[static_cast<std::size_t>(i)].track)
      if (o.view >= 0 && o.view < views) out[static_cast<std::size_t>(o.view)].push_back(i);
  // A track naming a view twice must not give two samples.
  for (auto& list : out) list.erase(std::unique(list.begin(), list.end()), list.end());
  return out;
}

data::DepthSampleView samples_for_view(const data::Scene& scene, int view, const std::vector<int>& points,
                                       const cv::Mat& labels, int superpixels, const DepthSampleParams& p,
                                       const cv::Mat& mesh_depth) {
  const data::Camera& cam = scene.cameras.at(static_cast<std::size_t>(view));
  CV_Assert(labels.type() == CV_32S && labels.cols == cam.width && labels.rows == cam.height);
  data::DepthSampleView out;
  out.name = cam.name;
  out.superpixels = superpixels;
  const double W = cam.width, H = cam.height;
  for (int i : points) {
    Eigen::Vector2d px;
    double z = 0;
    if (!cam.project(scene.points.at(static_cast<std::size_t>(i)).X, px, &z)) continue;  // behind
    if (!(z >= p.min_depth)) continue;
    // Pixel c covers [c, c+1): centres are at integer + 0.5.
    if (!(px.x() >= 0 && px.x() < W && px.y() >= 0 && px.y() < H)) continue;
    const int c = std::min(cam.width - 1, static_cast<int>(px.x()));
    const int r = std::min(cam.height - 1, static_cast<int>(px.y()));
    out.samples.push_back({labels.at<int>(r, c), px, z, 1.0, data::kSampleReal});
  }
  if (!mesh_depth.empty()) {
    CV_Assert(mesh_depth.type() == CV_64F && mesh_depth.size() == labels.size());
    const int step = std::max(1, p.mesh_step);
    // The depth map is the view's own z-buffer, so each sample is the
    // front-most surface: a superpixel never gets the depth of a surface
    // hidden behind it.
    for (int r = step / 2; r < mesh_depth.rows; r += step) {
      const double* d = mesh_depth.ptr<double>(r);
      for (int c = step / 2; c < mesh_depth.cols; c += step)
        if (d[c] > 0 && d[c] >= p.min_depth)
          out.samples.push_back({labels.at<int>(r, c), {c + 0.5, r + 0.5}, d[c], p.mesh_weight, data::kSampleFromMesh});
    }
  }
  std::stable_sort(out.samples.begin(), out.samples.end(),
                   [](const data::DepthSample& a, const data::DepthSample& b) { return a.superpixel < b.superpixel; });
  return out;
}

SampleStats sample_stats(const data::DepthSampleView& v) {
  SampleStats s;
  s.samples = v.samples.size();
  s.superpixels = v.superpixels;
  std::vector<int> per(static_cast<std::size_t>(std::max(0, v.superpixels)), 0);
  for (const auto& d : v.samples) {
    (d.flags & data::kSampleFromMesh ? s.from_mesh : s.from_points)++;
    if (d.superpixel >= 0 && d.superpixel < v.superpixels) ++per[static_cast<std::size_t>(d.superpixel)];
  }
  for (int n : per) s.with_three += n >= 3;
  return s;
}

}  // namespace ibrflow::depth_samples
