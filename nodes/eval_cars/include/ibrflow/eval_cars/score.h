// Scores the second half of the car chain (thesis §4.5-4.6: multi-view
// alignment, later morphing and mixed rendering) against a synthetic
// scene's truth: per true car found by a multi-view object, the silhouette
// IoU of its model with the car's true pixels (the instance mask) in every
// evaluated view where the car counts, at the initial pose, at the aligned
// one and of the morphed hull; the aligned pose's rotation and translation
// errors; the alignment's and the morph's seconds per car. Plain functions of read artifacts.
#pragma once

#include "ibrflow/data/metrics.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/eval_objects/score.h"

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ibrflow::eval_cars {

struct EvalCarsOptions {
  int min_pixels = 400;  // a car with fewer visible pixels in a view is not scored there
};

struct CarViews {
  std::string view;
  double iou_initial = 0, iou_aligned = 0;
  std::optional<double> iou_morphed;
};

struct CarResult {
  int car = 0, object = -1;
  std::string name;
  bool aligned = false;  // the pose came through ibr.pose.align and it moved the model
  std::optional<double> iou_initial, iou_aligned, iou_morphed;  // means over views
  std::optional<double> rotation_initial_deg, rotation_aligned_deg, translation_initial_pct, translation_aligned_pct;
  std::vector<CarViews> views;
};

struct CarsScore {
  std::vector<CarResult> cars;
  std::vector<std::pair<std::string, std::optional<double>>> values;  // cars.<key>
  std::vector<std::string> notes;
  std::optional<double> value(const std::string& key) const;
};

struct CarsInputs {
  data::TruthObjects truth;
  std::map<std::string, data::Camera> cameras;  // truth cameras by name
  std::map<std::string, cv::Mat> instance;      // CV_16U per view
  data::Detections detections;
  data::ObjectPoses poses;
  // Database mesh of a model (nullptr: none).
  std::function<const data::TriMesh*(int)> mesh;
  std::optional<double> align_seconds;  // ibr.pose.align's wall time, from the chain
  // The morphed mesh (world frame) of an object, or nullptr: ibr.mesh.morph
  // not linked, or the object was not morphed.
  std::function<const data::TriMesh*(int object)> morphed;
  std::optional<double> morph_seconds;
};

CarsScore score_cars(const CarsInputs& in, const EvalCarsOptions& o);

// values "cars.<key>", table cars_per_car.
data::Metrics to_metrics(const CarsScore& s);
json summary_json(const CarsScore& s);

}  // namespace ibrflow::eval_cars
