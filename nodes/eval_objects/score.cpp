#include "ibrflow/eval_objects/score.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <tuple>

namespace ibrflow::eval_objects {

std::optional<double> average_precision(std::vector<Hit> hits, int positives) {
  if (positives <= 0) return std::nullopt;
  std::stable_sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.score > b.score; });
  std::vector<double> rec{0.0}, prec{0.0};
  int tp = 0, fp = 0;
  for (const Hit& h : hits) {
    (h.tp ? tp : fp) += 1;
    rec.push_back(static_cast<double>(tp) / positives);
    prec.push_back(static_cast<double>(tp) / (tp + fp));
  }
  rec.push_back(1.0);
  prec.push_back(0.0);
  // The precision envelope: at each recall the best precision at that
  // recall or beyond (VOC 2010's all-point interpolation).
  for (std::size_t i = prec.size() - 1; i-- > 0;) prec[i] = std::max(prec[i], prec[i + 1]);
  double ap = 0;
  for (std::size_t i = 0; i + 1 < rec.size(); ++i) ap += (rec[i + 1] - rec[i]) * prec[i + 1];
  return ap;
}

bool counts(const data::TruthObjectView& v, const EvalObjectsOptions& o) {
  return v.pixels >= o.min_pixels && v.box.height() >= o.min_height_px;
}

const data::Box& truth_box(const data::TruthObjectView& v, const EvalObjectsOptions& o) {
  return o.box == "amodal" ? v.amodal : v.box;
}

void DetectionCounts::add(const DetectionCounts& o) {
  positives += o.positives;
  ignored += o.ignored;
  boxes += o.boxes;
  tp += o.tp;
  fp += o.fp;
  inferred_tp += o.inferred_tp;
  inferred_fp += o.inferred_fp;
  hits.insert(hits.end(), o.hits.begin(), o.hits.end());
}

namespace {

std::optional<double> ratio(int num, int den) {
  if (den <= 0) return std::nullopt;
  return static_cast<double>(num) / den;
}

// The true cars shown in a view (no pixel: not shown, whatever the amodal box).
std::vector<const data::TruthObjectView*> shown(const data::TruthObjects& t, const std::string& view) {
  std::vector<const data::TruthObjectView*> out;
  const auto it = t.views.find(view);
  if (it == t.views.end()) return out;
  for (const auto& v : it->second)
    if (v.pixels > 0) out.push_back(&v);
  return out;
}

// One greedy VOC pass over the boxes of one kind (detector or inferred) in a view.
void match_view(const std::vector<const data::TruthObjectView*>& gts, const std::vector<data::Detection>& boxes,
                bool inferred, const EvalObjectsOptions& o, DetectionCounts& c) {
  std::vector<int> order;
  for (std::size_t i = 0; i < boxes.size(); ++i)
    if (boxes[i].inferred == inferred) order.push_back(static_cast<int>(i));
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return boxes[static_cast<std::size_t>(a)].score > boxes[static_cast<std::size_t>(b)].score;
  });
  std::vector<bool> taken(gts.size(), false);
  for (int k : order) {
    const data::Detection& d = boxes[static_cast<std::size_t>(k)];
    double best = 0;
    int g = -1;
    for (std::size_t i = 0; i < gts.size(); ++i)
      if (const double v = data::iou(d.box, truth_box(*gts[i], o)); v > best) best = v, g = static_cast<int>(i);
    bool tp = false;
    if (g >= 0 && best >= o.iou) {
      if (!counts(*gts[static_cast<std::size_t>(g)], o)) continue;  // VOC "difficult": neither
      tp = !taken[static_cast<std::size_t>(g)];
      taken[static_cast<std::size_t>(g)] = true;
    }
    if (inferred) {
      (tp ? c.inferred_tp : c.inferred_fp) += 1;
    } else {
      (tp ? c.tp : c.fp) += 1;
      c.hits.push_back({d.score, tp});
    }
  }
}

}  // namespace

DetectionScore score_detections(const data::TruthObjects& truth, const data::Detections& d,
                                const EvalObjectsOptions& o) {
  DetectionScore s;
  for (const auto& v : d.views) {
    if (!truth.views.count(v.view)) {
      s.notes.push_back("detections view '" + v.view + "' has no ground truth: left out");
      continue;
    }
    ViewDetectionScore vs;
    vs.view = v.view;
    const auto gts = shown(truth, v.view);
    for (const auto* g : gts) (counts(*g, o) ? vs.counts.positives : vs.counts.ignored) += 1;
    vs.counts.boxes = static_cast<int>(
        std::count_if(v.boxes.begin(), v.boxes.end(), [](const data::Detection& b) { return !b.inferred; }));
    match_view(gts, v.boxes, false, o, vs.counts);
    match_view(gts, v.boxes, true, o, vs.counts);
    vs.ap = average_precision(vs.counts.hits, vs.counts.positives);
    vs.precision = ratio(vs.counts.tp, vs.counts.tp + vs.counts.fp);
    vs.recall = ratio(vs.counts.tp, vs.counts.positives);
    s.all.add(vs.counts);
    s.views.push_back(std::move(vs));
  }
  s.ap = average_precision(s.all.hits, s.all.positives);
  s.precision = ratio(s.all.tp, s.all.tp + s.all.fp);
  s.recall = ratio(s.all.tp, s.all.positives);
  s.inferred_precision = ratio(s.all.inferred_tp, s.all.inferred_tp + s.all.inferred_fp);
  if (s.all.positives == 0)
    s.notes.push_back(s.all.boxes ? "no true car to find in the evaluated views: AP and recall undefined"
                                  : "no true car and no detection: AP, precision and recall undefined");
  else if (s.all.tp + s.all.fp == 0)
    s.notes.push_back("no detection of a car that counts: precision undefined, AP and recall 0");
  return s;
}

std::vector<CarMatch> match_cars(const data::TruthObjects& truth, const data::Detections& d,
                                 const EvalObjectsOptions& o) {
  std::vector<CarMatch> cars;
  std::map<int, std::size_t> index;  // car id -> entry
  for (const auto& obj : truth.objects) {
    bool counted = false;
    for (const auto& v : d.views)
      for (const auto* g : shown(truth, v.view)) counted = counted || (g->id == obj.id && counts(*g, o));
    if (!counted) continue;
    index[obj.id] = cars.size();
    cars.push_back({obj.id, -1, 0});
  }
  // (car, object) -> votes, summed IoU
  std::map<std::pair<int, int>, std::pair<int, double>> votes;
  for (const auto& v : d.views)
    for (const auto* g : shown(truth, v.view)) {
      if (!index.count(g->id)) continue;
      double best = 0;
      int object = -1;
      for (const auto& b : v.boxes)
        if (b.object >= 0)
          if (const double x = data::iou(b.box, truth_box(*g, o)); x > best) best = x, object = b.object;
      if (object < 0 || best < o.iou) continue;
      auto& e = votes[{g->id, object}];
      e.first += 1;
      e.second += best;
    }
  std::vector<std::tuple<int, double, int, int>> pairs;  // votes, IoU sum, car, object
  for (const auto& [k, v] : votes) pairs.emplace_back(v.first, v.second, k.first, k.second);
  std::stable_sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) > std::get<0>(b) : std::get<1>(a) > std::get<1>(b);
  });
  std::set<int> used;
  for (const auto& [n, sum, car, object] : pairs) {
    CarMatch& m = cars[index.at(car)];
    if (m.object >= 0 || used.count(object)) continue;
    m.object = object;
    m.votes = n;
    used.insert(object);
  }
  return cars;
}

double similarity_scale(const Eigen::Matrix4d& m) { return std::cbrt(std::abs(m.topLeftCorner<3, 3>().determinant())); }

Eigen::Matrix3d similarity_rotation(const Eigen::Matrix4d& m) {
  const double s = similarity_scale(m);
  const Eigen::Matrix3d a = m.topLeftCorner<3, 3>() / (s > 0 ? s : 1.0);
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

double rotation_error_deg(const Eigen::Matrix4d& est, const Eigen::Matrix4d& gt) {
  const Eigen::Matrix3d r = similarity_rotation(est) * similarity_rotation(gt).transpose();
  const double c = std::clamp(0.5 * (r.trace() - 1.0), -1.0, 1.0);
  return std::acos(c) * 180.0 / M_PI;
}

std::optional<double> dims_error_pct(const Eigen::Vector3d& retrieved, const Eigen::Vector3d& truth) {
  double worst = 0;
  for (int k = 0; k < 3; ++k) {
    if (!(truth[k] > 0)) return std::nullopt;
    worst = std::max(worst, std::abs(retrieved[k] - truth[k]) / truth[k] * 100.0);
  }
  return worst;
}

std::optional<data::Box> projected_box(const std::vector<Eigen::Vector3d>& vertices,
                                       const Eigen::Matrix4d& model_to_world, const data::Camera& cam) {
  data::Box b{1e300, 1e300, -1e300, -1e300};
  bool any = false;
  for (const auto& v : vertices) {
    const Eigen::Vector3d X = model_to_world.topLeftCorner<3, 3>() * v + model_to_world.topRightCorner<3, 1>();
    Eigen::Vector2d px;
    if (!cam.project(X, px)) continue;
    any = true;
    b.x0 = std::min(b.x0, px.x()), b.y0 = std::min(b.y0, px.y());
    b.x1 = std::max(b.x1, px.x()), b.y1 = std::max(b.y1, px.y());
  }
  if (!any) return std::nullopt;
  b = data::clip(b, cam.width, cam.height);
  if (b.empty()) return std::nullopt;
  return b;
}

const std::vector<std::string>& metric_keys() {
  static const std::vector<std::string> k = {"detection_ap50",
                                             "detection_precision",
                                             "detection_recall",
                                             "inferred_precision",
                                             "retrieval_top1",
                                             "retrieval_top5",
                                             "retrieval_dims_error_pct",
                                             "retrieval_dims_within10",
                                             "rotation_error_deg_median",
                                             "rotation_error_deg_mean",
                                             "rotation_flip_share",
                                             "translation_error_pct_median",
                                             "scale_error_pct_median",
                                             "posed_box_iou_mean",
                                             "cars",
                                             "found",
                                             "seconds"};
  return k;
}

std::optional<double> ObjectsScore::value(const std::string& key) const {
  for (const auto& [k, v] : values)
    if (k == key) return v;
  return std::nullopt;
}

}  // namespace ibrflow::eval_objects
