// Scores the car chain of thesis ch. 4 (detection -> multi-view objects ->
// CAD retrieval -> initial pose) against the ground truth of a synthetic
// scene. Plain functions of the read artifacts, so they test without the
// runtime.
//
// Detection (thesis §4.2) is scored as PASCAL VOC scores detectors
// (Everingham et al., "The PASCAL Visual Object Classes challenge", IJCV
// 2010): boxes of all evaluated views pooled, sorted by score, each matched
// greedily to the true box of largest IoU in its view; IoU >= `iou` with a
// car not yet matched is a true positive, with one already matched a false
// positive (a duplicate), below `iou` a false positive. A true car too small
// or too hidden to expect (fewer than `min_pixels` visible pixels, or a
// visible box under `min_height_px` tall) is "ignored", VOC's "difficult": a
// box matching it is neither. AP is the all-point interpolated area under
// the precision/recall curve (VOC 2010 on). Boxes the multi-view reasoning
// added (`inferred`, §4.2.3) are matched in their own pass and give only
// inferred_precision: the detector did not score them.
//
// Only views the detections list are evaluated (the truth also holds views
// the detector never saw, such as held-out ones); a listed view the truth
// lacks is left out with a note.
//
// A true car is "found" when a multi-view object claims it: in each
// evaluated view where the car shows, the box (inferred ones included) of
// largest IoU with the car's box votes for its object when IoU >= `iou`;
// pairs (car, object) are then assigned one to one, most votes first (ties:
// summed IoU), so one object merging two cars finds only one.
//
// Retrieval (§4.3) and pose (§4.4) are scored per found car from the pose of
// its object. Rotations and the scale come from model_to_world (scale =
// cube root of |det|, rotation = the nearest rotation to the scaled-out
// block); translations compare the model origins (the centre of the ground
// contact) relative to the true length (dimensions[0], scene units = metres
// for synthetic scenes).
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <Eigen/Core>

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace ibrflow::eval_objects {

struct EvalObjectsOptions {
  int min_pixels = 400;         // fewer visible pixels: the car is ignored
  double min_height_px = 20;    // a lower visible box: the car is ignored
  double iou = 0.5;             // box overlap of a match (VOC's 0.5)
  std::string box = "visible";  // which true box boxes are matched to: visible | amodal
  int crop_height = 128;        // px of each panel of the per-car crops; 0: no crops
};

// One scored box: its score and whether it was a true positive.
struct Hit {
  double score = 0;
  bool tp = false;
};
// VOC all-point interpolated average precision of `hits` (any order; equal
// scores keep their order) against `positives` true cars; nullopt when
// positives <= 0 (nothing to find). No hit and positives > 0: 0.
std::optional<double> average_precision(std::vector<Hit> hits, int positives);

// Whether a true car counts (is not ignored) in a view: by its visible box
// and pixels, whatever `box` matches.
bool counts(const data::TruthObjectView& v, const EvalObjectsOptions& o);
// The true box boxes are matched to: visible or amodal, by o.box.
const data::Box& truth_box(const data::TruthObjectView& v, const EvalObjectsOptions& o);

struct DetectionCounts {
  int positives = 0;   // true cars that count
  int ignored = 0;     // true cars shown but ignored
  int boxes = 0;       // detector boxes (not inferred)
  int tp = 0, fp = 0;  // of those boxes; the rest matched ignored cars
  int inferred_tp = 0, inferred_fp = 0;
  std::vector<Hit> hits;
  void add(const DetectionCounts& o);
};

struct ViewDetectionScore {
  std::string view;
  DetectionCounts counts;
  std::optional<double> ap, precision, recall;
};

struct DetectionScore {
  std::vector<ViewDetectionScore> views;  // the evaluated views, in the detections' order
  DetectionCounts all;
  std::optional<double> ap, precision, recall, inferred_precision;
  std::vector<std::string> notes;  // why a figure is missing, views left out
};

DetectionScore score_detections(const data::TruthObjects& truth, const data::Detections& d,
                                const EvalObjectsOptions& o);

struct CarMatch {
  int car = 0;      // truth object id
  int object = -1;  // multi-view object id; -1: not found
  int votes = 0;    // views whose best box belongs to the object
};
// One entry per true car that counts in at least one evaluated view, in the
// truth's order.
std::vector<CarMatch> match_cars(const data::TruthObjects& truth, const data::Detections& d,
                                 const EvalObjectsOptions& o);

// The similarity's scale: cube root of |det| of its linear block.
double similarity_scale(const Eigen::Matrix4d& m);
// The rotation nearest (Frobenius, by SVD) to the linear block over its scale.
Eigen::Matrix3d similarity_rotation(const Eigen::Matrix4d& m);
// The angle of R_est R_gt^T, degrees in [0, 180].
double rotation_error_deg(const Eigen::Matrix4d& est, const Eigen::Matrix4d& gt);
// max over length, width, height of |retrieved - true| / true * 100;
// nullopt when a true dimension is not positive.
std::optional<double> dims_error_pct(const Eigen::Vector3d& retrieved, const Eigen::Vector3d& truth);
// The box of `vertices` (model frame) through model_to_world and the camera,
// clipped to the image; vertices behind the camera are left out. nullopt
// when no vertex is in front or the clipped box is empty.
std::optional<data::Box> projected_box(const std::vector<Eigen::Vector3d>& vertices,
                                       const Eigen::Matrix4d& model_to_world, const data::Camera& cam);

// A database model as scoring needs it.
struct ModelInfo {
  int index = 0;
  std::string name;
  Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
};

struct ScoreInputs {
  data::TruthObjects truth;
  std::map<std::string, data::Camera> cameras;  // the truth's, by name (for the posed boxes)
  data::Detections detections;
  std::optional<data::ObjectPoses> poses;
  std::optional<std::vector<ModelInfo>> models;  // the database's, when linked
  // The vertices of database model `index` (its MMM/mesh.ply), or nullptr
  // when there is none; unset without a database.
  std::function<const std::vector<Eigen::Vector3d>*(int index)> mesh;
};

struct CarScore {
  int car = 0;
  std::string name;  // the true model's
  int object = -1;
  bool in_database = true;
  std::optional<bool> top1, top5;  // in-database cars with a pose
  std::string retrieved;           // the first ranked name
  std::optional<double> dims_error_pct, rotation_deg, translation_pct, scale_pct, posed_box_iou;
  // For the crop: the evaluated view showing most of the car, its true
  // amodal box and the box of its object (or the best-overlapping) there.
  std::string best_view;
  data::Box true_box;
  std::optional<data::Box> detected_box;
  const data::ObjectPose* pose = nullptr;  // into ScoreInputs::poses
};

struct ObjectsScore {
  DetectionScore detection;
  std::vector<CarScore> cars;
  // Every key of metric_keys(), in that order; nullopt where undefined.
  std::vector<std::pair<std::string, std::optional<double>>> values;
  std::vector<std::string> notes;
  std::optional<double> value(const std::string& key) const;
};

// The short keys ("detection_ap50", ...) of the summary; metrics.json holds
// them as "objects.<key>".
const std::vector<std::string>& metric_keys();

// Everything but objects.seconds (set_seconds).
ObjectsScore score_objects(const ScoreInputs& in, const EvalObjectsOptions& o);

// The chain's cost from the producer records (manifest meta "producer",
// ibrflow/provenance.h) of the given artifacts, each producing node counted
// once: {"node", "type", "seconds"} rows and their sum; the sum is nullopt
// when no artifact has a record.
struct ChainTime {
  std::vector<std::tuple<std::string, std::string, double>> nodes;
  std::optional<double> seconds;
};
// `chain`: info["chain"] of the poses or detections (data::chain_with),
// used when present; otherwise the producer records of `artifacts`.
ChainTime chain_time(const std::vector<const Artifact*>& artifacts, const json& chain = json());
void set_seconds(ObjectsScore& s, const ChainTime& t);

// metrics.json: values "objects.<key>" (undefined ones left out: JSON has no
// NaN), tables objects_per_view (view, cars, ignored, boxes, tp, fp, ap50,
// precision, recall), objects_per_car (car, name, object, found, in_database,
// top1, top5, retrieved, dims_error_pct, rotation_error_deg,
// translation_error_pct, scale_error_pct, posed_box_iou, view, crop) and
// objects_timing (node, type, seconds). `crops`: car id -> file in the artifact.
data::Metrics to_metrics(const ObjectsScore& s, const ChainTime& t, const std::map<int, std::string>& crops);
// The summary with nulls, as the artifact's meta "objects" holds it:
// {"<key>": number | null}.
json summary_json(const ObjectsScore& s);

}  // namespace ibrflow::eval_objects
