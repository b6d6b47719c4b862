// The step every format shares: undistortion of observations and images,
// checks of every image against its camera, warnings, normalisation.
#include "raw.h"
#include "util.h"

#include <Eigen/LU>
#include <Eigen/SVD>

#include <map>
#include <set>

namespace ibrflow::scene_import::detail {

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m, const std::string& where) {
  if (!m.allFinite()) throw DataError(where + ": rotation is not finite");
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  if (R.determinant() < 0) throw DataError(where + ": rotation is a reflection (determinant < 0)");
  const double off = (m - R).norm();
  if (off > 1e-3)
    throw DataError(where + ": rotation is not orthonormal (off by " + std::to_string(off) + "; scaled or sheared?)");
  // Keep an exact input exact; only repair what text rounding left.
  return off < 1e-12 ? m : R;
}

namespace {

// Undistortion can diverge far outside a lens model's valid range; such
// observations are dropped (and counted) rather than failing the import.
std::size_t drop_non_finite(RawScene& raw) {
  std::size_t n = 0;
  for (auto& p : raw.points)
    n += static_cast<std::size_t>(std::erase_if(p.track, [](const data::Observation& o) { return !o.xy.allFinite(); }));
  return n;
}

void undistort_observations(RawScene& raw, Imported& out) {
  std::size_t lost = 0;
  for (std::size_t k = 0; k < raw.lenses.size(); ++k) {
    const Lens& lens = raw.lenses[k];
    if (!lens.distorted()) continue;
    std::vector<Eigen::Vector2d*> refs;
    for (auto& p : raw.points)
      for (auto& o : p.track)
        if (raw.views[static_cast<std::size_t>(o.view)].lens == k) refs.push_back(&o.xy);
    std::vector<Eigen::Vector2d> px;
    px.reserve(refs.size());
    for (auto* r : refs) px.push_back(*r);
    const UndistortStats st = undistort_pixels(lens, px);
    for (std::size_t i = 0; i < refs.size(); ++i) *refs[i] = px[i];
    lost += drop_non_finite(raw);
    if (st.inexact)
      out.warnings.push_back(std::to_string(st.inexact) + " of " + std::to_string(st.points) + " observations of the " +
                             lens.model + " camera of " + lens.where + " do not undistort exactly (up to " +
                             std::to_string(st.max_residual_px) + " px): outside the lens model's valid range?");
  }
  if (lost) out.warnings.push_back(std::to_string(lost) + " observations could not be undistorted and were dropped");
}

void warn_behind(const data::Scene& s, Imported& out) {
  std::size_t behind = 0, total = 0;
  std::string first;
  for (std::size_t i = 0; i < s.points.size(); ++i)
    for (const auto& o : s.points[i].track) {
      ++total;
      const auto& c = s.cameras[static_cast<std::size_t>(o.view)];
      if (c.to_camera(s.points[i].X).z() > 0) continue;
      if (!behind++) first = "point " + std::to_string(i) + " in view '" + c.name + "'";
    }
  if (behind)
    out.warnings.push_back(std::to_string(behind) + " of " + std::to_string(total) +
                           " observations have their point behind the camera (first: " + first + ")");
}

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

Imported finish(RawScene raw, const ImportOptions& opt) {
  Imported out;
  out.format = raw.format;
  out.detected_from = raw.detected_from;
  out.warnings = std::move(raw.warnings);
  data::Scene& s = out.scene;
  s.format = std::string(to_string(raw.format));
  s.source = raw.source;
  if (raw.views.empty()) throw DataError(raw.source + ": the model has no registered images");

  undistort_observations(raw, out);
  for (const auto& v : raw.views) {
    const Lens& l = raw.lenses[v.lens];
    data::Camera c;
    c.name = v.name;
    c.width = l.width;
    c.height = l.height;
    c.fx = l.fx, c.fy = l.fy, c.cx = l.cx, c.cy = l.cy;
    c.R = v.R;
    c.t = v.t;
    s.cameras.push_back(std::move(c));
  }

  std::map<std::size_t, UndistortMaps> maps;  // per lens: views share them
  const std::size_t n = raw.views.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (opt.check_cancel) opt.check_cancel();
    const RawView& v = raw.views[i];
    const Lens& l = raw.lenses[v.lens];
    cv::Size size;
    cv::Mat img;
    if (opt.load_images) {
      // Checked (regular file, whole PNG/JPEG) and decoded by OpenCV,
      // orientation tags ignored: COLMAP and Bundler calibrated the stored pixels.
      img = read_image(v.image, v.where);
      size = img.size();
    } else {
      size = image_size(v.image, v.where);
    }
    if (size.width != l.width || size.height != l.height)
      throw DataError(v.where + ": image '" + v.image.string() + "' is " + size_text(size.width, size.height) +
                      ", its camera (" + l.where + ") says " + size_text(l.width, l.height));
    if (opt.load_images) {
      if (l.distorted()) {
        auto it = maps.find(v.lens);
        if (it == maps.end()) it = maps.emplace(v.lens, undistort_maps(l)).first;
        img = undistort_image(img, it->second);
      }
      out.images.push_back(std::move(img));
    }
    if (opt.progress)
      opt.progress(static_cast<double>(i + 1) / static_cast<double>(n),
                   (opt.load_images ? "read " : "checked ") + v.name);
  }

  s.points = std::move(raw.points);
  s.mesh = std::move(raw.mesh);
  data::check_scene(s, raw.source);
  warn_behind(s, out);

  std::set<std::string> models;
  bool undistorted = false;
  for (const auto& l : raw.lenses) {
    models.insert(l.model);
    undistorted = undistorted || l.distorted();
  }
  s.extra = std::move(raw.extra);
  s.extra["format"] = s.format;
  s.extra["detected_from"] = out.detected_from;
  s.extra["camera_models"] = models;
  s.extra["undistorted"] = undistorted;
  s.extra["warnings"] = out.warnings;
  if (opt.normalise) data::normalise_scene(s);
  return out;
}

}  // namespace ibrflow::scene_import::detail
