// Initial pose of a retrieved CAD model (thesis §4.4.3, Eq. 4.1-4.2): the
// heading from retrieval (one yaw for all views), the position from the
// point nearest to every view's box-centre ray, the scale from the boxes'
// sizes at that distance; then position, heading and scale refined together
// so the projected model's box meets each detected box (Ceres, robust loss),
// edges of boxes cut by the image border ignored. Cars stand upright: the
// rotation is a yaw about the scene's up direction.
#pragma once

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

namespace ibrflow::pose_initial {

struct PoseOptions {
  bool free_scale = true;     // false: the model's metric size is kept (metric scenes)
  double yaw_prior_deg = 90;  // how far the refined heading may drift from retrieval's before it costs a box edge
  double loss_scale = 0.05;   // robust (Cauchy) scale of a box-edge residual, in box heights
  int max_iterations = 100;
  int max_points = 400;  // model vertices used for its projected box
  // Stand the model on the scene's points under it: the ground height is a
  // low percentile of the points within a car length of its centre.
  bool ground = false;
  double ground_sigma = 0.02;  // of the base's height above that ground, in model heights
  // A box cut by the border joins the fit of the whole boxes only if its
  // free edges lie within this many box heights of the whole boxes' pose,
  // and its IoU with that pose's clipped projection is at least cut_box_iou.
  double cut_box_tolerance = 0.25;
  double cut_box_iou = 0.5;
};

// The ground's height (along `up`) under `centre`: the 10th percentile of
// the scene points within `radius` of it in the ground plane; nullopt with
// fewer than 10 points.
std::optional<double> ground_height(const data::Scene& scene, const Eigen::Vector3d& centre, const Eigen::Vector3d& up,
                                    double radius);

// The point nearest to all rays (origins `o`, unit directions `d`) in least
// squares; false when fewer than two rays are far from parallel.
bool nearest_point(const std::vector<Eigen::Vector3d>& o, const std::vector<Eigen::Vector3d>& d, Eigen::Vector3d& x);

// The model-to-world similarity of a pose: origin t, heading yaw (deg, from
// e1 towards e2 about up) and scale s.
Eigen::Matrix4d pose_matrix(const Eigen::Vector3d& t, double yaw_deg, double s, const Eigen::Vector3d& up,
                            const Eigen::Vector3d& e1, const Eigen::Vector3d& e2);

// The box of `points` (model frame) under `model_to_world` seen by `c`; empty
// when a point is behind the camera.
data::Box projected_box(const std::vector<Eigen::Vector3d>& points, const Eigen::Matrix4d& model_to_world,
                        const data::Camera& c);

struct ViewBox {
  int camera = 0;
  data::Box box;
  bool cut[4] = {false, false, false, false};  // x0, y0, x1, y1 touch the image border
};

struct PoseResult {
  bool ok = false;
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double yaw_deg = 0, scale = 1, residual = 0;
  int iterations = 0, edges = 0, edges_ignored = 0;
  std::optional<double> ground;  // the ground height it stood on (PoseOptions::ground)
  std::string note;
};

// Poses one object: `points` are model vertices (model frame), `dims` the
// model's length, width, height, `yaw_deg` the retrieved heading.
PoseResult pose_object(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& dims, double yaw_deg,
                       const std::vector<ViewBox>& boxes, const data::Scene& scene, const Eigen::Vector3d& up,
                       const PoseOptions& o);

// Poses every retrieved object of `poses`.
data::ObjectPoses pose_objects(const data::ObjectPoses& poses, const data::Detections& det, const data::Scene& scene,
                               const std::vector<std::vector<Eigen::Vector3d>>& model_points,
                               const std::vector<Eigen::Vector3d>& model_dims, const PoseOptions& o);

}  // namespace ibrflow::pose_initial
