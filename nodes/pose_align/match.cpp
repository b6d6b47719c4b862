#include "ibrflow/pose_align/match.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace ibrflow::pose_align {

namespace {

int bin_of(const cv::Vec3b& c, int bins) {
  const int b = c[0] * bins / 256, g = c[1] * bins / 256, r = c[2] * bins / 256;
  return (b * bins + g) * bins + r;
}

std::vector<double> log_histogram(const cv::Mat& bgr, const cv::Mat& where, int bins) {
  std::vector<double> h(static_cast<std::size_t>(bins * bins * bins), 1.0);  // Laplace: no bin is impossible
  double total = static_cast<double>(h.size());
  for (int y = 0; y < bgr.rows; ++y)
    for (int x = 0; x < bgr.cols; ++x)
      if (where.at<std::uint8_t>(y, x)) {
        h[static_cast<std::size_t>(bin_of(bgr.at<cv::Vec3b>(y, x), bins))] += 1;
        total += 1;
      }
  for (double& v : h) v = std::log(v / total);
  return h;
}

bool pixel_of(const Eigen::Vector2d& q, int w, int h, int& x, int& y) {
  if (!(std::isfinite(q.x()) && std::isfinite(q.y()))) return false;
  x = static_cast<int>(std::floor(q.x()));
  y = static_cast<int>(std::floor(q.y()));
  return x >= 0 && y >= 0 && x < w && y < h;
}

// The edge pixel's position refined along `n` to the peak of the gradient
// magnitude (a parabola through three samples): Canny puts a step edge on
// either pixel beside it, half a pixel off, which biases the scale.
Eigen::Vector2d subpixel_edge(const ViewImage& im, int x, int y, const Eigen::Vector2d& n) {
  const Eigen::Vector2d c(x + 0.5, y + 0.5);
  const auto mag = [&](const Eigen::Vector2d& q) {
    int qx, qy;
    if (!pixel_of(q, im.gx.cols, im.gx.rows, qx, qy)) return -1.0;
    return std::hypot(static_cast<double>(im.gx.at<float>(qy, qx)), static_cast<double>(im.gy.at<float>(qy, qx)));
  };
  const double a = mag(c - n), b = mag(c), d = mag(c + n);
  const double den = a - 2 * b + d;
  if (a < 0 || d < 0 || !(den < -1e-9)) return c;
  return c + std::clamp(0.5 * (a - d) / den, -0.5, 0.5) * n;
}

}  // namespace

double ColourModel::energy(const cv::Mat& bgr, const Eigen::Vector2d& p, const Eigen::Vector2d& n, int samples) const {
  double e = 0;
  int x, y;
  for (int k = 1; k <= samples; ++k) {
    if (pixel_of(p - k * n, bgr.cols, bgr.rows, x, y))
      e -= log_fore[static_cast<std::size_t>(bin_of(bgr.at<cv::Vec3b>(y, x), bins))];
    if (pixel_of(p + k * n, bgr.cols, bgr.rows, x, y))
      e -= log_back[static_cast<std::size_t>(bin_of(bgr.at<cv::Vec3b>(y, x), bins))];
  }
  return e;
}

ColourModel colour_model(const cv::Mat& bgr, const cv::Mat& mask, int bins, int band, int margin) {
  ColourModel m;
  m.bins = std::clamp(bins, 2, 32);
  margin = std::max(1, margin);
  const auto disc = [](int r) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}); };
  cv::Mat fore, near, far;
  cv::erode(mask, fore, disc(margin));
  if (cv::countNonZero(fore) < 20) cv::erode(mask, fore, cv::Mat(), {-1, -1}, 1);
  cv::dilate(mask, near, disc(margin));
  cv::dilate(mask, far, disc(margin + band));
  m.log_fore = log_histogram(bgr, fore, m.bins);
  m.log_back = log_histogram(bgr, far & ~near, m.bins);
  return m;
}

ViewState view_state(const ViewImage& image, const std::vector<Eigen::Vector3d>& world_vertices,
                     const std::vector<Eigen::Vector3i>& faces, const AlignOptions& o) {
  ViewState v;
  v.image = &image;
  v.raster = rasterize(world_vertices, faces, image.camera);
  if (v.raster.box.empty()) return v;
  v.gradient = mask_gradient(v.raster.mask);
  v.contour = silhouette(v.raster, image.camera, o.contour_step, v.gradient);
  const int reach = std::max(1, static_cast<int>(std::lround(o.search_px * o.scale)));
  v.colour = colour_model(image.bgr, v.raster.mask, o.histogram_bins, std::max(8, 3 * o.colour_samples), reach);
  cv::Mat inner, edge;
  cv::erode(v.raster.mask, inner, cv::Mat(), {-1, -1}, 1);
  edge = v.raster.mask & ~inner;
  cv::distanceTransform(~edge, v.contour_distance, cv::DIST_L2, 3);
  return v;
}

std::vector<EdgeMatch> match_view(const ViewState& v, int view, const AlignOptions& o, int* candidates) {
  std::vector<EdgeMatch> out;
  if (!v.image) return out;
  const ViewImage& im = *v.image;
  const int reach = std::max(1, static_cast<int>(std::lround(o.search_px * o.scale)));
  const double cos_max = std::cos(o.angle_deg * M_PI / 180.0);
  int found = 0;
  for (const ContourPoint& cp : v.contour) {
    Eigen::Vector2d cand[2];
    int nc = 0, lx = -1, ly = -1;
    for (int t = 0; t <= reach && nc < 2; ++t)
      for (int side : {1, -1}) {
        if (nc >= 2 || (t == 0 && side < 0)) continue;
        const Eigen::Vector2d q = cp.px + side * t * cp.normal;
        int x, y;
        if (!pixel_of(q, im.edges.cols, im.edges.rows, x, y) || !im.edges.at<std::uint8_t>(y, x)) continue;
        if (x == lx && y == ly) continue;
        const Eigen::Vector2d g(im.gx.at<float>(y, x), im.gy.at<float>(y, x));
        const double gn = g.norm();
        // An edge of either polarity: a car can be darker or lighter than what is behind it.
        if (!(gn > 0) || std::abs(g.dot(cp.normal)) < cos_max * gn) continue;
        cand[nc++] = subpixel_edge(im, x, y, cp.normal);
        lx = x, ly = y;
      }
    if (nc == 0) continue;
    found += nc;
    int best = 0;
    if (o.colour_filter) {
      double e[2];
      for (int k = 0; k < nc; ++k) e[k] = v.colour.energy(im.bgr, cand[k], cp.normal, o.colour_samples);
      best = nc == 2 && e[1] < e[0] ? 1 : 0;
      if (e[best] > v.colour.energy(im.bgr, cp.px, cp.normal, o.colour_samples) + 1e-9) continue;
    }
    out.push_back({view, cp.X, cp.px, cand[best], cp.normal});
  }
  if (candidates) *candidates = found;
  return out;
}

std::vector<EdgeMatch> vote(const std::vector<EdgeMatch>& matches, const std::vector<ViewState>& views,
                            const AlignOptions& o, std::vector<int>& dropped) {
  dropped.assign(views.size(), 0);
  std::vector<EdgeMatch> kept;
  for (const EdgeMatch& m : matches) {
    const data::Camera& ci = views[static_cast<std::size_t>(m.view)].image->camera;
    const double z = ci.to_camera(m.X).z();
    const Eigen::Vector3d xc((m.target.x() - ci.cx) / ci.fx * z, (m.target.y() - ci.cy) / ci.fy * z, z);
    const Eigen::Vector3d moved = ci.R.transpose() * (xc - ci.t);
    int keep = 1, drop = 0;  // the matching view accepts its own match
    for (std::size_t j = 0; j < views.size(); ++j) {
      const ViewState& v = views[j];
      if (static_cast<int>(j) == m.view || !v.image || v.raster.box.empty()) continue;
      const data::Camera& cj = v.image->camera;
      Eigen::Vector2d a, b;
      if (!cj.project(m.X, a) || !cj.project(moved, b)) continue;
      int x, y;
      if (!pixel_of(a, cj.width, cj.height, x, y) || v.contour_distance.at<float>(y, x) > o.vote_band_px) continue;
      if ((b - a).norm() < 0.25) continue;  // the move is invisible there
      const Eigen::Vector2d g(v.gradient.gx.at<float>(y, x), v.gradient.gy.at<float>(y, x));
      const Eigen::Vector2d n = -g / std::max(g.norm(), 1e-6);
      if (!(n.norm() > 0.5)) continue;
      const double before = v.colour.energy(v.image->bgr, a, n, o.colour_samples);
      const double after = v.colour.energy(v.image->bgr, b, n, o.colour_samples);
      (after <= before ? keep : drop) += 1;
    }
    if (keep > drop)
      kept.push_back(m);
    else
      ++dropped[static_cast<std::size_t>(m.view)];
  }
  return kept;
}

}  // namespace ibrflow::pose_align
