// Multi-view alignment of a posed CAD model (thesis §4.5.2, Eq. 4.3-4.6):
// the rigid pose and scale that bring the model's silhouette onto the image
// edges of every view and its visible surface onto the scene's MVS points.
// Alternates matching (silhouette points to Canny edges searched along the
// silhouette normal, kept when the edge's gradient is within `angle_deg` of
// the normal, when the fore/background colour energy of Eq. 4.5 does not
// rise, and when most other views agree) with a Ceres solve over rotation
// (quaternion), translation and log scale about the object's centre, with a
// robust loss, until the pose stops moving.
#pragma once

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/pose_align/raster.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ibrflow::pose_align {

struct AlignOptions {
  double scale = 0.5;  // images, rasters and edges at this fraction of the views' size
  int rounds = 10;     // match <-> solve alternations at most
  int solver_iterations = 20;
  int contour_step = 2;   // px (scaled) between silhouette points
  double search_px = 24;  // edge search along the normal, each side, px of the views
  double angle_deg = 15;  // edge gradient vs silhouette normal (thesis: 15)
  double canny_low = 30, canny_high = 90;
  // The colour filter (Eq. 4.5) and the multi-view vote: each helps on
  // clutter; on the procedural test street either alone converges, both
  // together can reject the matches that would pull the pose back.
  bool colour_filter = false;
  int colour_samples = 5;  // px (scaled) sampled on each side of a candidate
  int histogram_bins = 8;  // per channel
  bool vote = false;
  double vote_band_px = 3;      // a view votes where the point lies this close to its silhouette (scaled px)
  double outlier_length = 0.2;  // E_3D pairs farther apart than this fraction of the car length are dropped
  double weight_3d = 1.0;       // of an E_3D residual (in px at its depth) against an edge residual
  int max_vertices = 2000;      // points sampled on the model surface, paired with MVS points
  double loss_px = 2.0;         // Huber scale of a residual, px of the views
  bool free_scale = true;
  int min_matches = 30;          // fewer edge matches + 3D pairs: the pose is kept
  double max_step_length = 0.5;  // a round moving the car more (fraction of length) is refused
  double max_step_deg = 30;      // or rotating it more
  double converge_deg = 0.25, converge_length = 3e-3;
};

// One view's image data, prepared once per view.
struct ViewImage {
  std::string name;
  data::Camera camera;  // scaled by AlignOptions::scale
  cv::Mat bgr;          // scaled
  cv::Mat edges;        // Canny, CV_8U
  cv::Mat gx, gy;       // grey gradients, CV_32F
};
ViewImage prepare_view(const cv::Mat& bgr, const data::Camera& c, const AlignOptions& o);

// The prepared views of a scene, each made (its image read by `image(camera
// index)`) when an object first needs it and shared by the objects after.
class ObjectViews {
 public:
  ObjectViews(const data::Scene& scene, std::function<cv::Mat(int camera)> image, const AlignOptions& o);
  // The views in which `det` has a box (detected or inferred) of `object`,
  // in camera order; views the scene lacks are left out.
  std::vector<const ViewImage*> of(const data::Detections& det, int object);

 private:
  const data::Scene& scene_;
  std::function<cv::Mat(int)> image_;
  AlignOptions options_;
  std::map<std::string, int> camera_of_;
  std::map<int, ViewImage> prepared_;
};

struct ViewAlignment {
  std::string view;
  int contour = 0, candidates = 0, matched = 0, voted_out = 0, pairs_3d = 0;
  double edge_rms_px = 0;  // of the kept matches after the last solve, px of the views
};

struct AlignResult {
  bool ok = false;  // false: the input pose is returned unchanged, `note` says why
  Eigen::Matrix4d model_to_world = Eigen::Matrix4d::Identity();
  double scale = 1;  // of model_to_world
  int rounds = 0, matches = 0, pairs_3d = 0;
  bool converged = false;
  double edge_rms_px = 0, rms_3d = 0;        // rms_3d in scene units
  double moved_length = 0, rotated_deg = 0;  // from the input pose, fraction of length and degrees
  std::vector<ViewAlignment> views;
  std::string note;
};

// `model` in the database's model frame; `length` its length in that frame
// (the pose's scale applies on top); `points` the scene's points near the
// object (world). Views that do not see the model are skipped.
AlignResult align_object(const data::TriMesh& model, double length, const Eigen::Matrix4d& model_to_world,
                         const std::vector<const ViewImage*>& views, const std::vector<Eigen::Vector3d>& points,
                         const AlignOptions& o, const std::function<void()>& check_cancel = {});

// A rotation angle in degrees (0 for the identity).
double rotation_deg(const Eigen::Matrix3d& R);

}  // namespace ibrflow::pose_align
