#include "ibrflow/data/objects.h"

#include "artifact_json.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ibrflow::data {
namespace {

double number(const json& j, const char* key, const std::string& where) {
  const json& v = detail::field(j, key, where);
  if (!v.is_number()) throw DataError(where + ": '" + key + "' is not a number");
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw DataError(where + ": '" + key + "' is not finite");
  return d;
}

Eigen::Vector3d vec3(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3) throw DataError(where + " is not 3 numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[static_cast<std::size_t>(i)].is_number()) throw DataError(where + " is not 3 numbers");
    v[i] = j[static_cast<std::size_t>(i)].get<double>();
    if (!std::isfinite(v[i])) throw DataError(where + " is not finite");
  }
  return v;
}

json detection_to_json(const Detection& d) {
  return {{"box", box_to_json(d.box)}, {"score", d.score},   {"class", d.cls},        {"truncated", d.truncated},
          {"component", d.component},  {"object", d.object}, {"inferred", d.inferred}};
}

Detection detection_from_json(const json& j, const std::string& where) {
  Detection d;
  d.box = box_from_json(detail::field(j, "box", where), where + " box");
  d.score = number(j, "score", where);
  d.cls = j.value("class", std::string("car"));
  d.truncated = j.value("truncated", false);
  d.component = j.value("component", -1);
  d.object = j.value("object", -1);
  d.inferred = j.value("inferred", false);
  return d;
}

}  // namespace

double iou(const Box& a, const Box& b) {
  if (a.empty() || b.empty()) return 0.0;
  const Box i{std::max(a.x0, b.x0), std::max(a.y0, b.y0), std::min(a.x1, b.x1), std::min(a.y1, b.y1)};
  const double inter = i.area(), uni = a.area() + b.area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

Box clip(const Box& b, int w, int h) {
  return {std::clamp(b.x0, 0.0, double(w)), std::clamp(b.y0, 0.0, double(h)), std::clamp(b.x1, 0.0, double(w)),
          std::clamp(b.y1, 0.0, double(h))};
}

bool touches_border(const Box& b, int w, int h, double margin) {
  return b.x0 <= margin || b.y0 <= margin || b.x1 >= w - margin || b.y1 >= h - margin;
}

json box_to_json(const Box& b) { return json::array({b.x0, b.y0, b.x1, b.y1}); }

Box box_from_json(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 4) throw DataError(where + " is not [x0, y0, x1, y1]");
  double v[4];
  for (std::size_t i = 0; i < 4; ++i) {
    if (!j[i].is_number()) throw DataError(where + " is not [x0, y0, x1, y1]");
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i])) throw DataError(where + " is not finite");
  }
  return {v[0], v[1], v[2], v[3]};
}

json matrix_to_json(const Eigen::Matrix4d& m) {
  json a = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(m(r, c));
  return a;
}

Eigen::Matrix4d matrix_from_json(const json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 16) throw DataError(where + " is not 16 numbers (a 4x4 matrix, row-major)");
  Eigen::Matrix4d m;
  for (int i = 0; i < 16; ++i) {
    const json& v = j[static_cast<std::size_t>(i)];
    if (!v.is_number() || !std::isfinite(v.get<double>())) throw DataError(where + " holds a non-finite entry");
    m(i / 4, i % 4) = v.get<double>();
  }
  return m;
}

json chain_with(const json& upstream_info, const std::string& node, const std::string& type, double seconds) {
  json chain = json::array();
  if (upstream_info.is_object() && upstream_info.contains("chain") && upstream_info["chain"].is_array())
    chain = upstream_info["chain"];
  chain.push_back({{"node", node}, {"type", type}, {"seconds", seconds}});
  return chain;
}

std::vector<int> non_maximum_suppression(const std::vector<Detection>& boxes, double threshold) {
  std::vector<int> order(boxes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return boxes[a].score > boxes[b].score; });
  std::vector<int> kept;
  for (int i : order) {
    bool keep = !boxes[static_cast<std::size_t>(i)].box.empty();
    for (int k : kept)
      if (keep && iou(boxes[static_cast<std::size_t>(i)].box, boxes[static_cast<std::size_t>(k)].box) > threshold)
        keep = false;
    if (keep) kept.push_back(i);
  }
  return kept;
}

void write_detections(ArtifactWriter& out, const Detections& d) {
  json views = json::array();
  std::size_t boxes = 0;
  for (const auto& v : d.views) {
    json b = json::array();
    for (const auto& x : v.boxes) b.push_back(detection_to_json(x));
    boxes += v.boxes.size();
    views.push_back({{"view", v.view}, {"width", v.width}, {"height", v.height}, {"boxes", b}});
  }
  json objects = json::array();
  for (const auto& o : d.objects)
    objects.push_back({{"id", o.id},
                       {"centre", {o.centre.x(), o.centre.y(), o.centre.z()}},
                       {"radius", o.radius},
                       {"views", o.views},
                       {"detected_in", o.detected_in}});
  out.write_json(
      "detections.json",
      {{"ibrflow_detections", 1}, {"detector", d.detector}, {"info", d.info}, {"views", views}, {"objects", objects}});
  out.meta()["views"] = d.views.size();
  out.meta()["boxes"] = boxes;
  out.meta()["objects"] = d.objects.size();
}

Detections read_detections(const Artifact& a) {
  detail::expect_type(a, DataType::Detections);
  const std::string where = detail::describe(a.dir()) + " detections.json";
  const json j = detail::read_json(a, "detections.json");
  if (!j.is_object() || j.value("ibrflow_detections", 0) != 1) throw DataError(where + ": no 'ibrflow_detections': 1");
  Detections d;
  d.detector = j.value("detector", std::string());
  d.info = j.value("info", json::object());
  for (const json& v : detail::index_views(j, where)) {
    ViewDetections vd;
    vd.view = detail::string_field(v, "view", where);
    const std::string at = where + " view '" + vd.view + "'";
    vd.width = detail::int_field(v, "width", 1, 1 << 20, at);
    vd.height = detail::int_field(v, "height", 1, 1 << 20, at);
    const json& boxes = detail::field(v, "boxes", at);
    if (!boxes.is_array()) throw DataError(at + ": 'boxes' is not an array");
    for (std::size_t i = 0; i < boxes.size(); ++i)
      vd.boxes.push_back(detection_from_json(boxes[i], at + " box " + std::to_string(i)));
    d.views.push_back(std::move(vd));
  }
  if (j.contains("objects")) {
    for (const json& o : j.at("objects")) {
      DetectedObject x;
      x.id = detail::int_field(o, "id", 0, 1 << 30, where + " object");
      const std::string at = where + " object " + std::to_string(x.id);
      x.centre = vec3(detail::field(o, "centre", at), at + " centre");
      x.radius = number(o, "radius", at);
      for (const json& v : detail::field(o, "views", at)) {
        const int vi = v.is_number_integer() ? v.get<int>() : -1;
        if (vi < 0 || vi >= static_cast<int>(d.views.size()))
          throw DataError(at + ": view index " + v.dump() + " is not one of the " + std::to_string(d.views.size()));
        x.views.push_back(vi);
      }
      x.detected_in = o.value("detected_in", 0);
      d.objects.push_back(std::move(x));
    }
  }
  return d;
}

void write_object_poses(ArtifactWriter& out, const ObjectPoses& p) {
  json objects = json::array();
  int posed = 0;
  for (const auto& o : p.objects) {
    json ranked = json::array(), views = json::array();
    for (const auto& r : o.ranked) ranked.push_back({{"model", r.model}, {"name", r.name}, {"score", r.score}});
    for (const auto& v : o.views)
      views.push_back({{"view", v.view},
                       {"viewpoint", v.viewpoint},
                       {"azimuth_deg", v.azimuth_deg},
                       {"elevation_deg", v.elevation_deg},
                       {"score", v.score}});
    posed += o.posed;
    objects.push_back({{"object", o.object},
                       {"ranked", ranked},
                       {"views", views},
                       {"posed", o.posed},
                       {"model", o.model},
                       {"name", o.name},
                       {"model_to_world", matrix_to_json(o.model_to_world)},
                       {"scale", o.scale},
                       {"residual", o.residual},
                       {"extra", o.extra}});
  }
  out.write_json("poses.json", {{"ibrflow_poses", 1}, {"info", p.info}, {"objects", objects}});
  out.meta()["objects"] = p.objects.size();
  out.meta()["posed"] = posed;
}

ObjectPoses read_object_poses(const Artifact& a) {
  detail::expect_type(a, DataType::ObjectPoses);
  const std::string where = detail::describe(a.dir()) + " poses.json";
  const json j = detail::read_json(a, "poses.json");
  if (!j.is_object() || j.value("ibrflow_poses", 0) != 1) throw DataError(where + ": no 'ibrflow_poses': 1");
  ObjectPoses p;
  p.info = j.value("info", json::object());
  const json& objects = detail::field(j, "objects", where);
  if (!objects.is_array()) throw DataError(where + ": 'objects' is not an array");
  for (const json& o : objects) {
    ObjectPose x;
    x.object = detail::int_field(o, "object", 0, 1 << 30, where);
    const std::string at = where + " object " + std::to_string(x.object);
    for (const json& r : detail::field(o, "ranked", at))
      x.ranked.push_back({r.value("model", -1), r.value("name", std::string()), number(r, "score", at + " ranked")});
    for (const json& v : detail::field(o, "views", at)) {
      ObjectViewMatch m;
      m.view = detail::string_field(v, "view", at);
      m.viewpoint = v.value("viewpoint", -1);
      m.azimuth_deg = number(v, "azimuth_deg", at);
      m.elevation_deg = number(v, "elevation_deg", at);
      m.score = number(v, "score", at);
      x.views.push_back(m);
    }
    x.posed = o.value("posed", false);
    x.model = o.value("model", -1);
    x.name = o.value("name", std::string());
    x.model_to_world = matrix_from_json(detail::field(o, "model_to_world", at), at + " model_to_world");
    x.scale = number(o, "scale", at);
    x.residual = number(o, "residual", at);
    x.extra = o.value("extra", json::object());
    p.objects.push_back(std::move(x));
  }
  return p;
}

TruthObjects read_truth_objects(const Artifact& truth) {
  const std::string where = detail::describe(truth.dir()) + " depth.json";
  const json j = detail::read_json(truth, "depth.json");
  TruthObjects t;
  if (!j.is_object() || !j.contains("objects")) return t;
  for (const json& o : j.at("objects")) {
    TruthObject x;
    x.id = detail::int_field(o, "id", 1, 65535, where + " object");
    const std::string at = where + " object " + std::to_string(x.id);
    x.model = o.value("model", std::string());
    x.name = o.value("name", std::string());
    x.dimensions = vec3(detail::field(o, "dimensions", at), at + " dimensions");
    x.model_to_world = matrix_from_json(detail::field(o, "model_to_world", at), at + " model_to_world");
    x.scale = number(o, "scale", at);
    t.objects.push_back(std::move(x));
  }
  for (const json& v : detail::index_views(j, where)) {
    const std::string name = detail::string_field(v, "name", where);
    auto& list = t.views[name];
    if (!v.contains("objects")) continue;
    for (const json& o : v.at("objects")) {
      TruthObjectView x;
      const std::string at = where + " view '" + name + "' object";
      x.id = detail::int_field(o, "id", 1, 65535, at);
      x.box = box_from_json(detail::field(o, "box", at), at + " box");
      x.amodal = box_from_json(detail::field(o, "amodal_box", at), at + " amodal_box");
      x.pixels = static_cast<long>(number(o, "pixels", at));
      x.truncated = o.value("truncated", false);
      list.push_back(x);
    }
  }
  return t;
}

}  // namespace ibrflow::data
