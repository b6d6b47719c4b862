#include "ibrflow/detect_multiview/group.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

namespace ibrflow::detect_multiview {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

Eigen::Vector3d at_depth(const data::Camera& c, double x, double y, double z) {
  const Eigen::Vector3d xc((x - c.cx) / c.fx * z, (y - c.cy) / c.fy * z, z);
  return c.R.transpose() * (xc - c.t);
}

struct Item {
  int view = 0, box = 0;
  double score = 0;
  Lifted lift;
  Eigen::Vector3d origin, dir;  // the box-centre ray
};

struct Cluster {
  std::vector<int> items, whole;  // all members; those not cut by the border
  std::set<int> views;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double width = 0, height = 0;  // of the object, scene units
};

// The point nearest to the members' box-centre rays (thesis §4.4.3 places
// objects this way too); nullopt when the rays are nearly parallel.
std::optional<Eigen::Vector3d> ray_centre(const std::vector<Item>& items, const std::vector<int>& members) {
  if (members.size() < 2) return std::nullopt;
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int m : members) {
    const Item& it = items[static_cast<std::size_t>(m)];
    const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - it.dir * it.dir.transpose();
    A += P;
    b += P * it.origin;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  if (!(eig.eigenvalues().minCoeff() > 1e-3 * static_cast<double>(members.size()))) return std::nullopt;
  const Eigen::Vector3d x = A.ldlt().solve(b);
  for (int m : members) {
    const Item& it = items[static_cast<std::size_t>(m)];
    if (!((x - it.origin).dot(it.dir) > 0)) return std::nullopt;  // behind a camera: not a crossing
  }
  return x.allFinite() ? std::optional<Eigen::Vector3d>(x) : std::nullopt;
}

// Per view, the points whose track observes it: found once for all boxes.
std::vector<std::vector<const data::ScenePoint*>> points_seen(const data::Scene& scene) {
  std::vector<std::vector<const data::ScenePoint*>> seen(scene.cameras.size());
  for (const auto& p : scene.points)
    for (const auto& ob : p.track)
      if (ob.view >= 0 && ob.view < static_cast<int>(seen.size()) &&
          (seen[static_cast<std::size_t>(ob.view)].empty() || seen[static_cast<std::size_t>(ob.view)].back() != &p))
        seen[static_cast<std::size_t>(ob.view)].push_back(&p);
  return seen;
}

Lifted lift(const data::Scene& scene, int view, const std::vector<const data::ScenePoint*>& seen, const data::Box& box,
            const GroupOptions& o) {
  const data::Camera& c = scene.cameras.at(static_cast<std::size_t>(view));
  const Eigen::Vector2d mid = box.centre();
  const double hw = 0.5 * o.central * box.width(), hh = 0.5 * o.central * box.height();
  std::vector<double> depths;
  for (const data::ScenePoint* pp : seen) {
    const data::ScenePoint& p = *pp;
    Eigen::Vector2d px;
    double z = 0;
    if (!c.project(p.X, px, &z)) continue;
    if (std::abs(px.x() - mid.x()) <= hw && std::abs(px.y() - mid.y()) <= hh) depths.push_back(z);
  }
  Lifted l;
  if (static_cast<int>(depths.size()) >= std::max(1, o.min_points)) {
    // The nearest third: points through windows, above a low roof or past a
    // textureless body lie behind the car.
    std::sort(depths.begin(), depths.end());
    depths.resize((depths.size() + 2) / 3);
    l.depth = median(depths);
    l.from_points = true;
  } else {
    l.depth = box.height() > 0 ? c.fy * o.prior_height / box.height() : 0;
  }
  if (!(l.depth > 0) || !std::isfinite(l.depth)) return Lifted{};
  l.centre = at_depth(c, mid.x(), mid.y(), l.depth);
  l.width = box.width() * l.depth / c.fx;
  l.height = box.height() * l.depth / c.fy;
  return l;
}

}  // namespace

Lifted lift_box(const data::Scene& scene, int view, const data::Box& box, const GroupOptions& o) {
  const auto seen = points_seen(scene);
  return lift(scene, view, seen.at(static_cast<std::size_t>(view)), box, o);
}

data::Detections group_detections(const data::Detections& in, const data::Scene& scene, const GroupOptions& o) {
  data::Detections out = in;
  out.objects.clear();
  std::map<std::string, int> cam_of;
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) cam_of[scene.cameras[i].name] = static_cast<int>(i);
  std::vector<int> view_cam(in.views.size(), -1);
  const auto seen = points_seen(scene);
  std::vector<Item> items;
  for (std::size_t v = 0; v < in.views.size(); ++v) {
    auto& boxes = out.views[v].boxes;
    // Earlier inferences are redone from the detections alone.
    std::erase_if(boxes, [](const data::Detection& d) { return d.inferred; });
    for (auto& b : boxes) b.object = -1;
    const auto it = cam_of.find(in.views[v].view);
    if (it == cam_of.end()) continue;
    view_cam[v] = it->second;
    for (std::size_t b = 0; b < boxes.size(); ++b) {
      const data::Camera& cam = scene.cameras[static_cast<std::size_t>(it->second)];
      const Eigen::Vector2d mid = boxes[b].box.centre();
      Item item{
          static_cast<int>(v), static_cast<int>(b),
          boxes[b].score,      lift(scene, it->second, seen[static_cast<std::size_t>(it->second)], boxes[b].box, o),
          cam.centre(),        cam.ray(mid.x(), mid.y())};
      if (item.lift.depth > 0) items.push_back(item);
    }
  }
  // Whole boxes first: a box cut by the border has its centre ray off the
  // car's centre, so it joins objects founded by whole ones.
  std::stable_sort(items.begin(), items.end(), [&](const Item& a, const Item& b) {
    const bool ta = out.views[static_cast<std::size_t>(a.view)].boxes[static_cast<std::size_t>(a.box)].truncated;
    const bool tb = out.views[static_cast<std::size_t>(b.view)].boxes[static_cast<std::size_t>(b.box)].truncated;
    return ta != tb ? tb : a.score > b.score;
  });
  // How well box i joins the members: the point nearest to all their
  // box-centre rays must lie near each ray (in object widths) and give every
  // box about the same object height at its distance. Rays, not the boxes'
  // own depths, decide: MVS points on shiny, textureless cars are few and
  // points past them put a box far behind (thesis §4.4.3 places objects
  // from the rays too). Parallel rays fall back to the lifted centres.
  const auto fit = [&](const std::vector<int>& members, int i, Eigen::Vector3d& centre) -> double {
    std::vector<int> all = members;
    all.push_back(i);
    const auto X = ray_centre(items, all);
    std::vector<double> widths, heights;
    double worst = 0;
    if (X) {
      for (int m : all) {
        const Item& it = items[static_cast<std::size_t>(m)];
        const data::Camera& cam = scene.cameras[static_cast<std::size_t>(view_cam[static_cast<std::size_t>(it.view)])];
        const double z = cam.to_camera(*X).z();
        const data::Box& b = out.views[static_cast<std::size_t>(it.view)].boxes[static_cast<std::size_t>(it.box)].box;
        widths.push_back(b.width() * z / cam.fx);
        heights.push_back(b.height() * z / cam.fy);
      }
      const double w = std::max(median(widths), 1e-12);
      for (int m : all) {
        const Item& it = items[static_cast<std::size_t>(m)];
        const Eigen::Vector3d rel = *X - it.origin;
        worst = std::max(worst, (rel - rel.dot(it.dir) * it.dir).norm() / w);
      }
      const auto [lo, hi] = std::minmax_element(heights.begin(), heights.end());
      if (!(*lo > 0) || *hi / *lo > 1.5) return 1e30;
      centre = *X;
      return worst;
    }
    const Item& it = items[static_cast<std::size_t>(i)];
    const Item& first = items[static_cast<std::size_t>(members.front())];
    centre = first.lift.centre;
    return (first.lift.centre - it.lift.centre).norm() / std::max({first.lift.width, it.lift.width, 1e-12});
  };
  const auto cut = [&](const Item& it) {
    return out.views[static_cast<std::size_t>(it.view)].boxes[static_cast<std::size_t>(it.box)].truncated;
  };
  // A box cut by the border joins an object whose centre projects into it,
  // the box extended past the cut edges, at a consistent height; it never
  // founds one (its centre ray misses the car's centre).
  const auto joins_cut = [&](const Cluster& c, const Item& it) -> double {
    const data::Camera& cam = scene.cameras[static_cast<std::size_t>(view_cam[static_cast<std::size_t>(it.view)])];
    const data::Box& b = out.views[static_cast<std::size_t>(it.view)].boxes[static_cast<std::size_t>(it.box)].box;
    Eigen::Vector2d px;
    double z = 0;
    if (!cam.project(c.centre, px, &z)) return 1e30;
    const double m = 1.5;
    const bool left = b.x0 <= m, right = b.x1 >= cam.width - m, top = b.y0 <= m, bottom = b.y1 >= cam.height - m;
    const bool inside =
        (left || px.x() >= b.x0) && (right || px.x() <= b.x1) && (top || px.y() >= b.y0) && (bottom || px.y() <= b.y1);
    if (!inside) return 1e30;
    if (!top && !bottom) {
      const double h = b.height() * z / cam.fy, hc = c.height;
      if (hc > 0 && (h / hc > 1.5 || hc / h > 1.5)) return 1e30;
    }
    // The box's free edge must lie within the object's half extent (1.5x
    // slack) of its centre: a neighbouring car's box, cut by the same
    // border, reaches further.
    const double wpx = c.width * cam.fx / z, hpx = c.height * cam.fy / z, k = 0.75;
    if (c.width > 0 && ((left && !right && b.x1 - px.x() > k * wpx) || (right && !left && px.x() - b.x0 > k * wpx)))
      return 1e30;
    if (c.height > 0 && ((top && !bottom && b.y1 - px.y() > k * hpx) || (bottom && !top && px.y() - b.y0 > k * hpx)))
      return 1e30;
    return std::abs(px.y() - b.centre().y()) / std::max(b.height(), 1.0);
  };
  std::vector<Cluster> clusters;
  for (int i = 0; i < static_cast<int>(items.size()); ++i) {
    const Item& it = items[static_cast<std::size_t>(i)];
    int best = -1;
    double best_d = 0;
    Eigen::Vector3d best_centre = it.lift.centre;
    for (int k = 0; k < static_cast<int>(clusters.size()); ++k) {
      const Cluster& c = clusters[static_cast<std::size_t>(k)];
      if (c.views.count(it.view)) continue;  // one box per view and object
      Eigen::Vector3d centre = c.centre;
      const double d = cut(it) ? joins_cut(c, it) : fit(c.whole, i, centre);
      if (d < o.merge && (best < 0 || d < best_d)) best = k, best_d = d, best_centre = centre;
    }
    if (best < 0) {
      if (cut(it)) continue;
      clusters.push_back({});
      best = static_cast<int>(clusters.size()) - 1;
    }
    Cluster& c = clusters[static_cast<std::size_t>(best)];
    c.items.push_back(i);
    c.views.insert(it.view);
    if (cut(it)) continue;
    c.whole.push_back(i);
    c.centre = best_centre;
    std::vector<double> ws, hs;
    for (int m : c.whole) {
      const Item& w = items[static_cast<std::size_t>(m)];
      const data::Camera& cam = scene.cameras[static_cast<std::size_t>(view_cam[static_cast<std::size_t>(w.view)])];
      const double z = std::max(cam.to_camera(c.centre).z(), 1e-12);
      const data::Box& b = out.views[static_cast<std::size_t>(w.view)].boxes[static_cast<std::size_t>(w.box)].box;
      ws.push_back(b.width() * z / cam.fx);
      hs.push_back(b.height() * z / cam.fy);
    }
    c.width = median(ws);
    c.height = median(hs);
  }
  for (const Cluster& c : clusters) {
    if (static_cast<int>(c.views.size()) < std::max(1, o.min_views)) continue;
    data::DetectedObject obj;
    obj.id = static_cast<int>(out.objects.size());
    obj.centre = c.centre;
    obj.detected_in = static_cast<int>(c.views.size());
    double score = 0;
    for (int m : c.items) {
      const Item& it = items[static_cast<std::size_t>(m)];
      out.views[static_cast<std::size_t>(it.view)].boxes[static_cast<std::size_t>(it.box)].object = obj.id;
      score += it.score / c.items.size();
    }
    obj.radius = 0.5 * std::hypot(c.width, c.height);
    for (std::size_t v = 0; v < out.views.size(); ++v) {
      if (c.views.count(static_cast<int>(v))) {
        obj.views.push_back(static_cast<int>(v));
        continue;
      }
      if (!o.infer_missing || view_cam[v] < 0) continue;
      const data::Camera& cam = scene.cameras[static_cast<std::size_t>(view_cam[v])];
      Eigen::Vector2d px;
      if (!cam.project(c.centre, px)) continue;
      // Each whole member box, moved to the object's centre (its depth in that view), then
      // seen from this view; the median of those boxes.
      std::vector<double> x0, y0, x1, y1;
      for (int m : c.whole) {
        const Item& it = items[static_cast<std::size_t>(m)];
        const data::Camera& mc = scene.cameras[static_cast<std::size_t>(view_cam[static_cast<std::size_t>(it.view)])];
        const data::Box& b = out.views[static_cast<std::size_t>(it.view)].boxes[static_cast<std::size_t>(it.box)].box;
        data::Box pb{1e300, 1e300, -1e300, -1e300};
        // The object's depth in that view, not the box's own: it may have
        // come from points behind the car.
        const double member_depth = mc.to_camera(c.centre).z();
        bool ok = member_depth > 0;
        for (const double bx : {b.x0, b.x1})
          for (const double by : {b.y0, b.y1}) {
            Eigen::Vector2d q;
            if (!cam.project(at_depth(mc, bx, by, member_depth), q)) ok = false;
            pb = {std::min(pb.x0, q.x()), std::min(pb.y0, q.y()), std::max(pb.x1, q.x()), std::max(pb.y1, q.y())};
          }
        if (!ok) continue;
        x0.push_back(pb.x0), y0.push_back(pb.y0), x1.push_back(pb.x1), y1.push_back(pb.y1);
      }
      if (x0.empty()) continue;
      const data::Box whole{median(x0), median(y0), median(x1), median(y1)};
      const data::Box in_image = data::clip(whole, cam.width, cam.height);
      if (whole.empty() || in_image.area() < o.min_visible * whole.area()) continue;
      data::Detection d;
      d.box = in_image;
      d.score = score;
      d.inferred = true;
      d.object = obj.id;
      d.truncated = data::touches_border(whole, cam.width, cam.height);
      out.views[v].boxes.push_back(d);
      obj.views.push_back(static_cast<int>(v));
    }
    out.objects.push_back(obj);
  }
  return out;
}

}  // namespace ibrflow::detect_multiview
