#include "ibrflow/eval_cars/score.h"

#include "ibrflow/data/stats.h"
#include "ibrflow/pose_align/raster.h"

#include <algorithm>
#include <numeric>

namespace ibrflow::eval_cars {
namespace {

// Figures of no car are undefined, not 0.
std::optional<double> mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nullopt;
  return std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
}
std::optional<double> median_of(const std::vector<double>& v) {
  return v.empty() ? std::nullopt : std::optional<double>(data::median(v));
}

double world_iou(const data::TriMesh& world, const data::Camera& c, const cv::Mat& truth) {
  return pose_align::mask_iou(pose_align::rasterize(world.vertices, world.faces, c).mask, truth);
}

double translation_pct(const Eigen::Matrix4d& est, const data::TruthObject& t) {
  return (est.topRightCorner<3, 1>() - t.model_to_world.topRightCorner<3, 1>()).norm() / t.dimensions.x() * 100.0;
}

}  // namespace

std::optional<double> CarsScore::value(const std::string& key) const {
  for (const auto& [k, v] : values)
    if (k == key) return v;
  return std::nullopt;
}

CarsScore score_cars(const CarsInputs& in, const EvalCarsOptions& o) {
  CarsScore s;
  eval_objects::EvalObjectsOptions eo;
  eo.min_pixels = o.min_pixels;
  std::vector<double> iou0, iou1, iou2, rot0, rot1, tr0, tr1;
  int aligned = 0, posed = 0, morphed = 0;
  for (const auto& m : eval_objects::match_cars(in.truth, in.detections, eo)) {
    if (m.object < 0) continue;
    const data::ObjectPose* p = nullptr;
    for (const auto& q : in.poses.objects)
      if (q.object == m.object) p = &q;
    if (!p || !p->posed) continue;
    const data::TruthObject* t = nullptr;
    for (const auto& q : in.truth.objects)
      if (q.id == m.car) t = &q;
    if (!t) continue;
    ++posed;
    CarResult c;
    c.car = m.car, c.object = m.object, c.name = t->name;
    Eigen::Matrix4d initial = p->model_to_world;
    if (p->extra.contains("align") && p->extra["align"].contains("initial_model_to_world")) {
      initial = data::matrix_from_json(p->extra["align"]["initial_model_to_world"], "align.initial_model_to_world");
      c.aligned = p->extra["align"].value("ok", false);
    }
    aligned += c.aligned;
    c.rotation_initial_deg = eval_objects::rotation_error_deg(initial, t->model_to_world);
    c.rotation_aligned_deg = eval_objects::rotation_error_deg(p->model_to_world, t->model_to_world);
    if (t->dimensions.x() > 0) {
      c.translation_initial_pct = translation_pct(initial, *t);
      c.translation_aligned_pct = translation_pct(p->model_to_world, *t);
      tr0.push_back(*c.translation_initial_pct);
      tr1.push_back(*c.translation_aligned_pct);
    }
    rot0.push_back(*c.rotation_initial_deg);
    rot1.push_back(*c.rotation_aligned_deg);
    const data::TriMesh* mesh = in.mesh ? in.mesh(p->model) : nullptr;
    const data::TriMesh* morph = in.morphed ? in.morphed(m.object) : nullptr;
    morphed += morph != nullptr;
    if (mesh) {
      // Posed once per car, rasterised per view.
      const data::TriMesh at_initial{pose_align::transformed(mesh->vertices, initial), mesh->faces};
      const data::TriMesh at_aligned{pose_align::transformed(mesh->vertices, p->model_to_world), mesh->faces};
      std::vector<double> a, b, mm;
      for (const auto& v : in.detections.views) {
        const auto tv = in.truth.views.find(v.view);
        const auto cam = in.cameras.find(v.view);
        const auto inst = in.instance.find(v.view);
        if (tv == in.truth.views.end() || cam == in.cameras.end() || inst == in.instance.end()) continue;
        for (const auto& g : tv->second) {
          if (g.id != m.car || g.pixels < o.min_pixels) continue;
          const cv::Mat truth = inst->second == g.id;
          CarViews cv{v.view, world_iou(at_initial, cam->second, truth), world_iou(at_aligned, cam->second, truth),
                      std::nullopt};
          if (morph) mm.push_back(*(cv.iou_morphed = world_iou(*morph, cam->second, truth)));
          a.push_back(cv.iou_initial);
          b.push_back(cv.iou_aligned);
          c.views.push_back(cv);
        }
      }
      c.iou_initial = mean_of(a);
      c.iou_aligned = mean_of(b);
      c.iou_morphed = mean_of(mm);
      if (c.iou_initial) iou0.push_back(*c.iou_initial), iou1.push_back(*c.iou_aligned);
      if (c.iou_morphed) iou2.push_back(*c.iou_morphed);
    }
    s.cars.push_back(c);
  }
  if (posed == 0) s.notes.push_back("no found car has a posed model: the cars' figures are undefined");
  if (posed > 0 && aligned == 0) s.notes.push_back("no pose came through ibr.pose.align: aligned = initial");
  // Alignment and morph per object they worked on (false objects cost too):
  // the cost the second half adds per car.
  int worked = 0;
  for (const auto& q : in.poses.objects) worked += q.posed && q.extra.contains("align");
  std::optional<double> per_car;
  if (in.align_seconds && worked > 0) per_car = *in.align_seconds / worked;
  if (per_car && in.morph_seconds && worked > 0) *per_car += *in.morph_seconds / worked;
  s.values = {{"iou_initial", mean_of(iou0)},
              {"iou_aligned", mean_of(iou1)},
              {"iou_morphed", mean_of(iou2)},
              {"rotation_error_deg_initial_median", median_of(rot0)},
              {"rotation_error_deg_aligned_median", median_of(rot1)},
              {"translation_error_pct_initial_median", median_of(tr0)},
              {"translation_error_pct_aligned_median", median_of(tr1)},
              {"aligned", static_cast<double>(aligned)},
              {"morphed", static_cast<double>(morphed)},
              {"posed", static_cast<double>(posed)},
              {"seconds_per_car", per_car}};
  return s;
}

data::Metrics to_metrics(const CarsScore& s) {
  data::Metrics m;
  for (const auto& [k, v] : s.values)
    if (v) m.set("cars." + k, *v);
  const auto cell = [](const std::optional<double>& v) { return v ? json(*v) : json(nullptr); };
  data::MetricsTable& t = m.table("cars_per_car");
  t.columns = {"car",
               "name",
               "object",
               "aligned",
               "iou_initial",
               "iou_aligned",
               "iou_morphed",
               "rotation_initial_deg",
               "rotation_aligned_deg",
               "translation_initial_pct",
               "translation_aligned_pct"};
  for (const auto& c : s.cars)
    t.rows.push_back({c.car, c.name, c.object, c.aligned, cell(c.iou_initial), cell(c.iou_aligned), cell(c.iou_morphed),
                      cell(c.rotation_initial_deg), cell(c.rotation_aligned_deg), cell(c.translation_initial_pct),
                      cell(c.translation_aligned_pct)});
  return m;
}

json summary_json(const CarsScore& s) {
  json j = json::object();
  for (const auto& [k, v] : s.values) j[k] = v ? json(*v) : json(nullptr);
  return j;
}

}  // namespace ibrflow::eval_cars
