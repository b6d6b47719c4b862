// CAD model retrieval for multi-view objects (thesis §4.4.2; Aubry et al.
// 2014 "Seeing 3D chairs" for whitened HOG matching of renders): each view's
// crop of the object is described like the database renders, compared with
// every render, and the scores are summed over views under the constraint
// that the views' azimuths around the object differ as the cameras do: one
// heading of the model explains all views at once.
#pragma once

#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <vector>

namespace ibrflow::cad_retrieve {

struct RetrieveOptions {
  // Descriptor normalisation: "none" (cosine of HOG), "mean" (the database's
  // mean removed), "lda" (whitened by the database's shrunk covariance).
  std::string whiten = "mean";
  double shrinkage = 0.2;         // lda: share of the diagonal mixed into the covariance
  int yaw_steps = 180;            // headings tried (2 deg)
  bool use_inferred = false;      // inferred boxes (multi-view) vote too
  int top = 10;                   // ranked models kept per object
  bool constrain_azimuth = true;  // sum over views under one heading; else each view's best
};

// The scene's up direction: the mean of the cameras' up (-y) axes, unit.
Eigen::Vector3d scene_up(const data::Scene& scene);

// Azimuth (deg, of the camera around the object, from e1 towards e2 in the
// ground plane of `up`) and elevation (deg above that plane) of camera `c`
// seen from `centre`; e1, e2 complete `up` to a right-handed basis.
struct Bearing {
  double azimuth_deg = 0, elevation_deg = 0;
};
void ground_basis(const Eigen::Vector3d& up, Eigen::Vector3d& e1, Eigen::Vector3d& e2);
Bearing bearing(const data::Camera& c, const Eigen::Vector3d& centre, const Eigen::Vector3d& up);

// Descriptors whitened as `o` says (rows unit length), and the transform
// applied to query descriptors.
struct Whitening {
  cv::Mat mean;       // 1 x D
  cv::Mat transform;  // D x D, empty unless lda
  cv::Mat apply(const cv::Mat& rows) const;
};
Whitening fit_whitening(const cv::Mat& descriptors, const RetrieveOptions& o);

// Ranks the database's models for every object of `det` (grouped by
// ibr.detect.multiview); `images[i]` is the image of scene camera i.
data::ObjectPoses retrieve(const data::Detections& det, const data::Scene& scene, const std::vector<cv::Mat>& images,
                           const cad_database::Database& db, const RetrieveOptions& o);

}  // namespace ibrflow::cad_retrieve
