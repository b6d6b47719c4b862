// Depth samples per superpixel (thesis §3.2): the MVS
// points each view sees, projected into it and assigned to the superpixel
// under them, plus optional samples of the scene mesh's front-most surface.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

#include <opencv2/core.hpp>

#include <optional>
#include <string_view>
#include <vector>

namespace ibrflow::depth_samples {

enum class Visibility {
  Track,       // a point is used only in the views of its track (PMVS-style visibility)
  ProjectAll,  // every point in every view, with no occlusion test: ghosts when a
               // point behind a foreground object lands on the object's superpixels
};
std::optional<Visibility> visibility_from_string(std::string_view s);

struct DepthSampleParams {
  Visibility visibility = Visibility::Track;
  bool use_mesh = true;      // when the scene has a mesh
  int mesh_step = 4;         // px between mesh samples
  double mesh_weight = 1.0;  // weight of mesh samples (points get 1)
  double min_depth = 1e-4;   // scene units; nearer samples are dropped, and the near clip plane
};

// Camera-space Z of the front-most mesh surface at every pixel centre,
// 0 where no triangle covers it (CV_64F, the camera's size). Triangles are
// clipped at z = near; depth is interpolated perspective-correctly, so a
// planar triangle gives its exact plane depth.
cv::Mat rasterize_depth(const data::TriMesh& mesh, const data::Camera& cam, double near);

// Point indices each view may use (sorted), by `v`.
std::vector<std::vector<int>> points_per_view(const data::Scene& scene, Visibility v);

// Samples of one view: the listed points that project inside the image in
// front of the camera, then mesh samples on a `mesh_step` grid where
// `mesh_depth` (may be empty) has a surface. Sorted by superpixel, stable.
data::DepthSampleView samples_for_view(const data::Scene& scene, int view, const std::vector<int>& points,
                                       const cv::Mat& labels, int superpixels, const DepthSampleParams& p,
                                       const cv::Mat& mesh_depth = {});

struct SampleStats {
  std::size_t samples = 0, from_points = 0, from_mesh = 0;
  int superpixels = 0;
  int with_three = 0;  // superpixels with >= 3 samples: the rest need depth synthesis
  double fraction_with_three() const { return superpixels > 0 ? double(with_three) / superpixels : 0.0; }
  double mean_per_superpixel() const { return superpixels > 0 ? double(samples) / superpixels : 0.0; }
};
SampleStats sample_stats(const data::DepthSampleView& v);

}  // namespace ibrflow::depth_samples
