// The per-car part of the scoring (retrieval, pose, posed boxes) and the
// summary's forms on disk.
#include "ibrflow/eval_objects/score.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace ibrflow::eval_objects {
namespace {

std::optional<double> mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}

std::optional<double> median_of(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::optional<double> share(int num, int den) {
  if (den <= 0) return std::nullopt;
  return static_cast<double>(num) / den;
}

const data::TruthObject& truth_object(const data::TruthObjects& t, int id) {
  for (const auto& o : t.objects)
    if (o.id == id) return o;
  throw std::logic_error("eval_objects: car " + std::to_string(id) + " is not in the truth");
}

// The evaluated view showing most of the car, its amodal box and the box
// the chain gave it there.
void place_crop(CarScore& c, const data::TruthObjects& t, const data::Detections& d, const EvalObjectsOptions& o) {
  long most = 0;
  for (const auto& v : d.views) {
    const auto it = t.views.find(v.view);
    if (it == t.views.end()) continue;
    for (const auto& g : it->second) {
      if (g.id != c.car || g.pixels <= most) continue;
      most = g.pixels;
      c.best_view = v.view;
      c.true_box = g.amodal;
      c.detected_box.reset();
      double best = 0;
      for (const auto& b : v.boxes) {
        // The found object's own box first: it is what the chain used.
        const double x = data::iou(b.box, truth_box(g, o)) + (c.object >= 0 && b.object == c.object ? 2.0 : 0.0);
        if (x > best) best = x, c.detected_box = b.box;
      }
    }
  }
}

const ModelInfo* find_model(const std::vector<ModelInfo>& models, const data::RankedModel& r) {
  for (const auto& m : models)
    if (m.index == r.model) return &m;
  for (const auto& m : models)
    if (m.name == r.name) return &m;
  return nullptr;
}

struct Pools {
  std::vector<double> rotation, translation, scale, ious, dims;
  int ranked = 0, top1 = 0, top5 = 0, out_of_database = 0, within10 = 0, flips = 0, unposed = 0, no_mesh = 0;
};

void score_retrieval(CarScore& c, const data::TruthObject& t, const ScoreInputs& in, Pools& p) {
  std::vector<data::RankedModel> ranked = c.pose ? c.pose->ranked : std::vector<data::RankedModel>{};
  if (ranked.empty() && c.pose && !c.pose->name.empty()) ranked.push_back({c.pose->model, c.pose->name, 0.0});
  c.retrieved = ranked.empty() ? std::string() : ranked.front().name;
  c.in_database = !in.models || std::any_of(in.models->begin(), in.models->end(),
                                            [&](const ModelInfo& m) { return m.name == t.name; });
  if (c.in_database) {
    ++p.ranked;
    c.top1 = !ranked.empty() && ranked.front().name == t.name;
    c.top5 = std::any_of(ranked.begin(), ranked.begin() + static_cast<long>(std::min<std::size_t>(5, ranked.size())),
                         [&](const data::RankedModel& r) { return r.name == t.name; });
    p.top1 += *c.top1;
    p.top5 += *c.top5;
    return;
  }
  // Leave-one-model-out: the best the database can do is a model of the
  // car's size, so the retrieved model's dimensions are what is scored.
  ++p.out_of_database;
  if (ranked.empty()) return;
  if (const ModelInfo* m = find_model(*in.models, ranked.front()))
    if ((c.dims_error_pct = dims_error_pct(m->dimensions, t.dimensions))) {
      p.dims.push_back(*c.dims_error_pct);
      p.within10 += *c.dims_error_pct <= 10.0;
    }
}

void score_pose(CarScore& c, const data::TruthObject& t, const ScoreInputs& in, Pools& p) {
  if (!c.pose || !c.pose->posed) {
    ++p.unposed;
    return;
  }
  const Eigen::Matrix4d& est = c.pose->model_to_world;
  c.rotation_deg = rotation_error_deg(est, t.model_to_world);
  p.rotation.push_back(*c.rotation_deg);
  // Front and back of a car look alike: a turn by half a circle is the
  // typical gross error, counted apart from the spread of the small ones.
  p.flips += *c.rotation_deg > 150.0;
  if (t.dimensions.x() > 0) {
    c.translation_pct =
        (est.topRightCorner<3, 1>() - t.model_to_world.topRightCorner<3, 1>()).norm() / t.dimensions.x() * 100.0;
    p.translation.push_back(*c.translation_pct);
  }
  if (const double s_gt = similarity_scale(t.model_to_world); s_gt > 0) {
    c.scale_pct = std::abs(similarity_scale(est) / s_gt - 1.0) * 100.0;
    p.scale.push_back(*c.scale_pct);
  }
  const std::vector<Eigen::Vector3d>* vertices = in.mesh && c.pose->model >= 0 ? in.mesh(c.pose->model) : nullptr;
  if (!vertices) {
    ++p.no_mesh;
    return;
  }
  std::vector<double> mine;
  for (const auto& v : in.detections.views) {
    const auto tv = in.truth.views.find(v.view);
    const auto cam = in.cameras.find(v.view);
    if (tv == in.truth.views.end() || cam == in.cameras.end()) continue;
    for (const auto& g : tv->second) {
      if (g.id != c.car || g.pixels <= 0) continue;
      const auto b = projected_box(*vertices, est, cam->second);
      mine.push_back(b ? data::iou(*b, g.amodal) : 0.0);
    }
  }
  c.posed_box_iou = mean_of(mine);
  p.ious.insert(p.ious.end(), mine.begin(), mine.end());
}

}  // namespace

ObjectsScore score_objects(const ScoreInputs& in, const EvalObjectsOptions& o) {
  ObjectsScore s;
  s.detection = score_detections(in.truth, in.detections, o);
  s.notes = s.detection.notes;
  Pools p;
  int found = 0;
  for (const CarMatch& m : match_cars(in.truth, in.detections, o)) {
    const data::TruthObject& t = truth_object(in.truth, m.car);
    CarScore c;
    c.car = m.car;
    c.name = t.name;
    c.object = m.object;
    place_crop(c, in.truth, in.detections, o);
    if (m.object >= 0) {
      ++found;
      if (in.poses)
        for (const auto& pose : in.poses->objects)
          if (pose.object == m.object) {
            c.pose = &pose;
            break;
          }
      if (in.poses) {
        score_retrieval(c, t, in, p);
        score_pose(c, t, in, p);
      }
    }
    s.cars.push_back(std::move(c));
  }
  const int cars = static_cast<int>(s.cars.size());
  if (cars && !found) s.notes.push_back("no true car was found by a multi-view object: retrieval and pose undefined");
  if (!in.poses) s.notes.push_back("no poses linked: retrieval and pose figures undefined");
  if (in.poses && !in.models)
    s.notes.push_back(
        "no database linked: every true model is taken to be in it (retrieval scored by name), "
        "posed boxes undefined");
  if (in.poses && p.unposed)
    s.notes.push_back(std::to_string(p.unposed) + " found car(s) have no posed model: left out of the pose errors");
  if (in.models && p.no_mesh)
    s.notes.push_back(std::to_string(p.no_mesh) + " posed car(s) name no database mesh: left out of the posed boxes");
  const DetectionScore& d = s.detection;
  s.values = {{"detection_ap50", d.ap},
              {"detection_precision", d.precision},
              {"detection_recall", d.recall},
              {"inferred_precision", d.inferred_precision},
              {"retrieval_top1", share(p.top1, p.ranked)},
              {"retrieval_top5", share(p.top5, p.ranked)},
              {"retrieval_dims_error_pct", mean_of(p.dims)},
              {"retrieval_dims_within10", share(p.within10, p.out_of_database)},
              {"rotation_error_deg_median", median_of(p.rotation)},
              {"rotation_error_deg_mean", mean_of(p.rotation)},
              {"rotation_flip_share", share(p.flips, static_cast<int>(p.rotation.size()))},
              {"translation_error_pct_median", median_of(p.translation)},
              {"scale_error_pct_median", median_of(p.scale)},
              {"posed_box_iou_mean", mean_of(p.ious)},
              {"cars", static_cast<double>(cars)},
              {"found", static_cast<double>(found)},
              {"seconds", std::nullopt}};
  return s;
}

ChainTime chain_time(const std::vector<const Artifact*>& artifacts, const json& chain) {
  ChainTime t;
  // The chain the object nodes recorded: every node from the detector on.
  if (chain.is_array() && !chain.empty()) {
    for (const auto& c : chain) {
      const double s = c.value("seconds", 0.0);
      t.nodes.emplace_back(c.value("node", std::string()), c.value("type", std::string()), s);
      t.seconds = t.seconds.value_or(0.0) + s;
    }
    return t;
  }
  std::set<std::pair<std::string, std::string>> seen;
  for (const Artifact* a : artifacts) {
    if (!a || !a->meta().contains("producer") || !a->meta()["producer"].is_object()) continue;
    const json& p = a->meta()["producer"];
    const std::string node = p.value("node", std::string()), type = p.value("type", std::string());
    // One node's several outputs (detections and poses of one node) carry one record.
    if (!seen.insert({node, type}).second) continue;
    const double s = p.contains("wall_s") && p["wall_s"].is_number() ? p["wall_s"].get<double>() : 0.0;
    t.nodes.emplace_back(node, type, s);
    t.seconds = t.seconds.value_or(0.0) + s;
  }
  return t;
}

void set_seconds(ObjectsScore& s, const ChainTime& t) {
  for (auto& [k, v] : s.values)
    if (k == "seconds") v = t.seconds;
  if (!t.seconds) s.notes.push_back("no producer record in the linked inputs: seconds undefined");
}

namespace {
json cell(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json cell(const std::optional<bool>& v) { return v ? json(*v) : json(nullptr); }
}  // namespace

data::Metrics to_metrics(const ObjectsScore& s, const ChainTime& t, const std::map<int, std::string>& crops) {
  data::Metrics m;
  for (const auto& [k, v] : s.values)
    if (v) m.set("objects." + k, *v);
  data::MetricsTable& views = m.table("objects_per_view");
  views.columns = {"view", "cars", "ignored", "boxes", "tp", "fp", "ap50", "precision", "recall"};
  for (const auto& v : s.detection.views)
    views.rows.push_back({v.view, v.counts.positives, v.counts.ignored, v.counts.boxes, v.counts.tp, v.counts.fp,
                          cell(v.ap), cell(v.precision), cell(v.recall)});
  data::MetricsTable& cars = m.table("objects_per_car");
  cars.columns = {"car",
                  "name",
                  "object",
                  "found",
                  "in_database",
                  "top1",
                  "top5",
                  "retrieved",
                  "dims_error_pct",
                  "rotation_error_deg",
                  "translation_error_pct",
                  "scale_error_pct",
                  "posed_box_iou",
                  "view",
                  "crop"};
  for (const auto& c : s.cars) {
    const auto crop = crops.find(c.car);
    cars.rows.push_back({c.car, c.name, c.object, c.object >= 0, c.in_database, cell(c.top1), cell(c.top5), c.retrieved,
                         cell(c.dims_error_pct), cell(c.rotation_deg), cell(c.translation_pct), cell(c.scale_pct),
                         cell(c.posed_box_iou), c.best_view, crop == crops.end() ? json(nullptr) : json(crop->second)});
  }
  data::MetricsTable& timing = m.table("objects_timing");
  timing.columns = {"node", "type", "seconds"};
  for (const auto& [node, type, sec] : t.nodes) timing.rows.push_back({node, type, sec});
  return m;
}

json summary_json(const ObjectsScore& s) {
  json j = json::object();
  for (const auto& [k, v] : s.values) j[k] = cell(v);
  return j;
}

}  // namespace ibrflow::eval_objects
