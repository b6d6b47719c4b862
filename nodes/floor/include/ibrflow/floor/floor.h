// The floor plane (thesis App. A): MVS misses the textureless ground seen at
// grazing angles and depth synthesis fills it with fronto-parallel
// billboards (thesis Fig. 5.2). The floor is found once in the point cloud
// and the superpixels that show it get samples on it, so planes, labels and
// renderers treat the ground as one consistent plane.
//
// find_floor: sequential RANSAC planes in the points (recentred, double);
// the floor is the plane with the most inliers among those whose normal is
// within max_tilt of the cameras' up (orthogonal to their level image x
// axes, or their mean -y axis when those are parallel) and that lies below
// most camera centres; refined by least squares on its inliers.
//
// label_floor (Eq. A.1, per view over its superpixels, two labels):
//   E_g  orientation and position: a superpixel with 3+ samples fits a
//        local plane, whose angle to the floor and the samples' distance to
//        it make the floor label cheap or dear; fewer samples: distance only;
//        none: the share of the border of its patch of unsampled superpixels
//        whose samples lie on the floor (ours: MVS misses textureless ground,
//        and then all around; a patch it missed inside sampled road is an
//        object on it, a car's paint and glass). A superpixel whose centre ray does not meet the floor
//        in front of the camera cannot be floor (the sky).
//   E_a  appearance: a Gaussian mixture of the Lab colours of superpixels
//        whose samples lie on the floor against one of those whose samples
//        do not (-log of the posterior).
//   E_c  photo-consistency (ours, not in the thesis): the superpixel's pixels
//        put on the floor must look the same from the nearest views. The
//        road passes; car paint without samples, whose colour E_a may take
//        for the road's, lands elsewhere in the other views and fails.
//   E_p  scribbles: superpixels a stroke crosses are held to its label.
//   Potts smoothness between neighbouring superpixels, weighted by their
//   colour similarity; solved by one graph cut (libmaxflow).
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace ibrflow::floor {

struct FloorOptions {
  int iterations = 1000;          // RANSAC draws per plane
  double inlier_distance = 0.01;  // fraction of the scene's scale (median point distance from the centroid)
  double max_tilt = 15;           // degrees between the floor's normal and the cameras' up
  int planes = 6;                 // planes extracted in turn before the floor is chosen
  double min_inliers = 0.01;      // a plane needs this share of the points
  std::uint32_t seed = 1;
};

struct FloorPlane {
  bool found = false;
  std::string why;                  // when not found
  Eigen::Vector3d normal{0, 0, 1};  // unit, towards the cameras
  double offset = 0;                // normal . X + offset = 0
  double scale = 1;                 // the scene's scale the distances were measured in
  double tilt_deg = 0;              // against the cameras' up
  long inliers = 0;
  double signed_distance(const Eigen::Vector3d& X) const { return normal.dot(X) + offset; }
};

// Throws std::invalid_argument for no cameras.
FloorPlane find_floor(const std::vector<Eigen::Vector3d>& points, const std::vector<data::Camera>& cameras,
                      const FloorOptions& o);

// Floor and other colour models (E_a), fitted on superpixel mean colours.
class Appearance {
 public:
  Appearance() = default;
  // Lab means of floor and of other superpixels; fewer than 2 * components
  // of either leaves the model empty (E_a then costs nothing).
  Appearance(const std::vector<Eigen::Vector3d>& floor, const std::vector<Eigen::Vector3d>& other, int components);
  bool empty() const { return floor_.empty() || other_.empty(); }
  // P(floor | colour) in [0, 1]; 0.5 when empty.
  double floor_probability(const Eigen::Vector3d& lab) const;

 private:
  struct Gaussian {
    double weight;
    Eigen::Vector3d mean;
    Eigen::Matrix3d inverse;
    double log_norm;
  };
  static std::vector<Gaussian> fit(const std::vector<Eigen::Vector3d>& x, int components);
  static double log_density(const std::vector<Gaussian>& g, const Eigen::Vector3d& x);
  std::vector<Gaussian> floor_, other_;
};

struct LabelOptions {
  double max_angle = 20;   // degrees: a local plane this far from the floor's orientation costs the most
  double distance = 0.02;  // fraction of the scale: samples this far from the floor cost the most
  double geometry_weight = 1;
  double appearance_weight = 1;
  double smoothness = 0.5;     // Potts weight between neighbours
  double gamma_colour = 0.01;  // per squared Lab difference
  double photo_weight = 1;     // weight of E_c
  double photo_sigma = 8;      // E_c: mean absolute colour difference (levels) at which P(floor) is 1/e
  int photo_views = 2;         // E_c: the nearest views compared (0: off)
  // E_g for a superpixel without samples: the share of the border of its
  // patch of unsampled superpixels that MVS sampled on the floor, times
  // this, against the floor label (a car in a sampled road).
  double unsampled_weight = 4;
};

// What a view's scribbles say per superpixel: 1 floor, 0 other, -1 none.
using Scribbles = std::vector<int>;

// 1 where the superpixel is floor. `samples` are the view's (real ones are
// used); `consistency` is floor_consistency's (empty: E_c off). Throws
// std::invalid_argument for samples of superpixels the view does not have.
std::vector<std::uint8_t> label_floor(const data::Camera& camera, const data::SuperpixelView& view,
                                      const data::DepthSampleView& samples, const FloorPlane& floor,
                                      const Appearance& appearance, const Scribbles& scribbles, const LabelOptions& o,
                                      const std::vector<double>& consistency = {});

// E_c per superpixel: P(floor) = exp(-(e / photo_sigma)^2), e the smallest
// over `others` of the mean absolute BGR difference between up to 8 x 8 of
// its pixels and where their floor points land in that view (a view judges
// when half of them land inside it); -1 where none judges or the ray misses
// the floor. Images are 8-bit BGR. Throws std::invalid_argument otherwise.
std::vector<double> floor_consistency(const data::Camera& camera, const cv::Mat& image,
                                      const data::SuperpixelView& view, const FloorPlane& floor,
                                      const std::vector<const data::Camera*>& others,
                                      const std::vector<const cv::Mat*>& other_images, const LabelOptions& o);

// Indices of the `count` cameras whose centres are nearest camera i's.
std::vector<int> nearest_views(const std::vector<const data::Camera*>& cameras, std::size_t i, int count);

// Superpixels whose samples mostly lie on the floor (for the appearance
// model): 1 floor, 0 other (samples off it), -1 too few samples.
std::vector<int> sample_votes(const data::Camera& camera, const data::DepthSampleView& samples, int superpixels,
                              const FloorPlane& floor, const LabelOptions& o);

// Samples on the floor plane for a floor superpixel: the rays through up to
// `count` of its pixels (a grid over its bounding box, inside it) meet the
// plane; none where they miss it.
std::vector<data::DepthSample> floor_samples(const data::Camera& camera, const data::SuperpixelView& view, int id,
                                             const FloorPlane& floor, int count);

}  // namespace ibrflow::floor
