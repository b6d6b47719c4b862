#include "ibrflow/scene_triangulate/triangulate.h"

#include <Eigen/Dense>
#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <set>

namespace ibrflow::scene_triangulate {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d axis(const data::Camera& c) { return c.R.row(2).transpose(); }

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const double n = a.norm() * b.norm();
  if (!(n > 0)) return 0;
  return std::acos(std::clamp(a.dot(b) / n, -1.0, 1.0)) * 180.0 / kPi;
}

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

// Linear triangulation in normalised image coordinates, about `origin` so
// that large world coordinates keep their precision.
std::optional<Eigen::Vector3d> dlt(const std::vector<data::Camera>& cams, const std::vector<data::Observation>& track,
                                   const Eigen::Vector3d& origin) {
  Eigen::MatrixXd A(2 * track.size(), 4);
  for (std::size_t i = 0; i < track.size(); ++i) {
    const data::Camera& c = cams[static_cast<std::size_t>(track[i].view)];
    if (!(c.fx != 0 && c.fy != 0)) return std::nullopt;
    Eigen::Matrix<double, 3, 4> P;
    P.leftCols<3>() = c.R;
    P.col(3) = c.t + c.R * origin;
    const double u = (track[i].xy.x() - c.cx) / c.fx, v = (track[i].xy.y() - c.cy) / c.fy;
    A.row(static_cast<Eigen::Index>(2 * i)) = u * P.row(2) - P.row(0);
    A.row(static_cast<Eigen::Index>(2 * i + 1)) = v * P.row(2) - P.row(1);
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::Vector4d h = svd.matrixV().col(3);
  if (!(std::abs(h.w()) > 1e-12 * h.head<3>().norm()) || !h.allFinite()) return std::nullopt;
  return Eigen::Vector3d(h.head<3>() / h.w() + origin);
}

// Squared pixel error, or infinity behind the camera.
double error2(const data::Camera& c, const Eigen::Vector3d& X, const Eigen::Vector2d& xy) {
  Eigen::Vector2d p;
  if (!c.project(X, p)) return std::numeric_limits<double>::infinity();
  return (p - xy).squaredNorm();
}

double cost(const std::vector<data::Camera>& cams, const std::vector<data::Observation>& track,
            const Eigen::Vector3d& X) {
  double s = 0;
  for (const auto& ob : track) s += error2(cams[static_cast<std::size_t>(ob.view)], X, ob.xy);
  return s;
}

// A few Gauss-Newton steps on the summed squared reprojection error; a
// step that does not lower it is not taken.
Eigen::Vector3d refine(const std::vector<data::Camera>& cams, const std::vector<data::Observation>& track,
                       Eigen::Vector3d X) {
  double current = cost(cams, track, X);
  for (int it = 0; it < 8 && std::isfinite(current); ++it) {
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero();
    for (const auto& ob : track) {
      const data::Camera& c = cams[static_cast<std::size_t>(ob.view)];
      const Eigen::Vector3d xc = c.to_camera(X);
      if (!(xc.z() > 1e-12)) return X;
      const double iz = 1.0 / xc.z();
      Eigen::Matrix<double, 2, 3> dp;
      dp << c.fx * iz, 0, -c.fx * xc.x() * iz * iz, 0, c.fy * iz, -c.fy * xc.y() * iz * iz;
      const Eigen::Matrix<double, 2, 3> J = dp * c.R;
      const Eigen::Vector2d r = c.project_camera(xc) - ob.xy;
      JtJ += J.transpose() * J;
      Jtr += J.transpose() * r;
    }
    const Eigen::Vector3d step = JtJ.ldlt().solve(-Jtr);
    if (!step.allFinite()) break;
    const Eigen::Vector3d next = X + step;
    const double c2 = cost(cams, track, next);
    if (!(c2 < current)) break;
    const bool small = step.norm() <= 1e-12 * (1.0 + X.norm());
    X = next;
    current = c2;
    if (small) break;
  }
  return X;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[static_cast<std::size_t>(x)] != x) {
      parent[static_cast<std::size_t>(x)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(x)])];
      x = parent[static_cast<std::size_t>(x)];
    }
    return x;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
  }
};

std::array<std::uint8_t, 3> colour(const std::vector<cv::Mat>& images, const std::vector<data::Observation>& obs) {
  double sum[3] = {0, 0, 0};
  int n = 0;
  for (const auto& ob : obs) {
    if (static_cast<std::size_t>(ob.view) >= images.size()) continue;
    const cv::Mat& im = images[static_cast<std::size_t>(ob.view)];
    if (im.empty() || im.type() != CV_8UC3) continue;
    const int x = std::clamp(static_cast<int>(std::floor(ob.xy.x())), 0, im.cols - 1);
    const int y = std::clamp(static_cast<int>(std::floor(ob.xy.y())), 0, im.rows - 1);
    const cv::Vec3b bgr = im.at<cv::Vec3b>(y, x);
    for (int k = 0; k < 3; ++k) sum[k] += bgr[2 - k];
    ++n;
  }
  if (n == 0) return {128, 128, 128};
  std::array<std::uint8_t, 3> rgb{};
  for (int k = 0; k < 3; ++k) rgb[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>(std::lround(sum[k] / n));
  return rgb;
}

}  // namespace

ViewFeatures detect_features(const cv::Mat& image, int max_features) {
  ViewFeatures f;
  if (image.empty()) return f;
  cv::Mat grey;
  if (image.channels() == 3)
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
  else
    grey = image;
  if (grey.depth() != CV_8U) grey.convertTo(grey, CV_8U);
  std::vector<cv::KeyPoint> kps;
  cv::Mat desc;
  cv::SIFT::create(std::max(1, max_features))->detectAndCompute(grey, cv::noArray(), kps, desc);
  // SIFT may return more than asked when scores tie at the cut.
  const std::size_t n = std::min(kps.size(), static_cast<std::size_t>(std::max(0, max_features)));
  f.xy.reserve(n);
  f.descriptors.create(static_cast<int>(n), desc.cols > 0 ? desc.cols : 128, CV_32F);
  for (std::size_t i = 0; i < n; ++i) {
    // OpenCV puts the first pixel's centre at 0, the scene at 0.5.
    f.xy.emplace_back(kps[i].pt.x + 0.5, kps[i].pt.y + 0.5);
    const cv::Mat row = desc.row(static_cast<int>(i));
    const double norm = cv::norm(row);
    cv::Mat dst = f.descriptors.row(static_cast<int>(i));
    if (norm > 0)
      row.convertTo(dst, CV_32F, 1.0 / norm);
    else
      dst.setTo(0);
  }
  return f;
}

std::vector<std::pair<int, int>> choose_pairs(const std::vector<data::Camera>& cameras, int neighbours,
                                              double max_axis_deg) {
  std::set<std::pair<int, int>> pairs;
  const int n = static_cast<int>(cameras.size());
  // The scale below which two centres count as one.
  double extent = 0;
  for (const auto& c : cameras) extent = std::max(extent, (c.centre() - cameras[0].centre()).norm());
  const double same = 1e-9 * std::max(extent, 1e-300);
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> cand;
    const Eigen::Vector3d ci = cameras[static_cast<std::size_t>(i)].centre();
    for (int j = 0; j < n; ++j) {
      if (j == i) continue;
      const data::Camera& cj = cameras[static_cast<std::size_t>(j)];
      const double d = (cj.centre() - ci).norm();
      if (!(d > same) || angle_deg(axis(cameras[static_cast<std::size_t>(i)]), axis(cj)) > max_axis_deg) continue;
      cand.emplace_back(d, j);
    }
    std::sort(cand.begin(), cand.end());
    for (std::size_t k = 0; k < cand.size() && static_cast<int>(k) < neighbours; ++k)
      pairs.emplace(std::min(i, cand[k].second), std::max(i, cand[k].second));
  }
  return {pairs.begin(), pairs.end()};
}

Eigen::Matrix3d fundamental(const data::Camera& a, const data::Camera& b) {
  const Eigen::Matrix3d R = b.R * a.R.transpose();
  const Eigen::Vector3d t = b.t - R * a.t;
  const double scale = std::max({1.0, a.t.norm(), b.t.norm()});
  if (!(t.norm() > 1e-12 * scale)) return Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d E = cross_matrix(t.normalized()) * R;
  const Eigen::Matrix3d F = b.K().inverse().transpose() * E * a.K().inverse();
  const double fn = F.norm();
  if (!(fn > 0) || !F.allFinite()) return Eigen::Matrix3d::Zero();
  return F / fn;
}

std::vector<std::pair<int, int>> match_pair(const ViewFeatures& a, const ViewFeatures& b, const Eigen::Matrix3d& F,
                                            const TriangulateOptions& o) {
  std::vector<std::pair<int, int>> out;
  if (a.xy.empty() || b.xy.empty() || !(F.norm() > 0) || a.descriptors.cols != b.descriptors.cols) return out;
  const int dims = a.descriptors.cols;
  // best match of each feature of b: (distance, index in a)
  std::vector<std::pair<double, int>> owner(b.xy.size(), {std::numeric_limits<double>::infinity(), -1});
  for (std::size_t i = 0; i < a.xy.size(); ++i) {
    const Eigen::Vector3d l = F * a.xy[i].homogeneous();
    const double ln = std::hypot(l.x(), l.y());
    if (!(ln > 0)) continue;
    const double band = o.epipolar_px * ln;
    const float* da = a.descriptors.ptr<float>(static_cast<int>(i));
    double best = std::numeric_limits<double>::infinity(), second = best;
    int best_j = -1;
    for (std::size_t j = 0; j < b.xy.size(); ++j) {
      if (std::abs(l.x() * b.xy[j].x() + l.y() * b.xy[j].y() + l.z()) > band) continue;
      const float* db = b.descriptors.ptr<float>(static_cast<int>(j));
      double dot = 0;
      for (int k = 0; k < dims; ++k) dot += static_cast<double>(da[k]) * db[k];
      const double d = std::sqrt(std::max(0.0, 2.0 - 2.0 * dot));
      if (d < best) {
        second = best, best = d, best_j = static_cast<int>(j);
      } else if (d < second) {
        second = d;
      }
    }
    if (best_j < 0 || !(best <= o.max_distance)) continue;
    if (std::isfinite(second) && !(best <= o.ratio * second)) continue;
    auto& own = owner[static_cast<std::size_t>(best_j)];
    if (best < own.first) own = {best, static_cast<int>(i)};
  }
  for (std::size_t j = 0; j < owner.size(); ++j)
    if (owner[j].second >= 0) out.emplace_back(owner[j].second, static_cast<int>(j));
  std::sort(out.begin(), out.end());
  return out;
}

std::optional<TrackFit> triangulate_track(const std::vector<data::Camera>& cameras,
                                          std::vector<data::Observation> track, const TriangulateOptions& o,
                                          Rejected* why) {
  const auto reject = [&](Rejected r) -> std::optional<TrackFit> {
    if (why) *why = r;
    return std::nullopt;
  };
  const std::size_t min_views = static_cast<std::size_t>(std::max(2, o.min_track));
  if (track.size() < min_views) return reject(Rejected::TooFewViews);
  for (const auto& ob : track)
    if (ob.view < 0 || static_cast<std::size_t>(ob.view) >= cameras.size() || !ob.xy.allFinite())
      return reject(Rejected::Degenerate);
  const double limit2 = o.reprojection_px * o.reprojection_px;
  Eigen::Vector3d X;
  for (;;) {
    const auto x0 = dlt(cameras, track, cameras[static_cast<std::size_t>(track[0].view)].centre());
    if (!x0) return reject(Rejected::Degenerate);
    X = refine(cameras, track, *x0);
    std::size_t worst = 0;
    double worst_e2 = -1;
    for (std::size_t i = 0; i < track.size(); ++i) {
      const double e2 = error2(cameras[static_cast<std::size_t>(track[i].view)], X, track[i].xy);
      if (!(e2 <= worst_e2)) worst_e2 = e2, worst = i;
    }
    if (worst_e2 <= limit2) break;
    track.erase(track.begin() + static_cast<std::ptrdiff_t>(worst));
    if (track.size() < min_views) return reject(Rejected::Reprojection);
  }
  TrackFit fit;
  fit.X = X;
  double max_angle = 0, sum = 0;
  for (std::size_t i = 0; i < track.size(); ++i) {
    const Eigen::Vector3d ri = X - cameras[static_cast<std::size_t>(track[i].view)].centre();
    sum += std::sqrt(error2(cameras[static_cast<std::size_t>(track[i].view)], X, track[i].xy));
    for (std::size_t j = i + 1; j < track.size(); ++j)
      max_angle = std::max(max_angle, angle_deg(ri, X - cameras[static_cast<std::size_t>(track[j].view)].centre()));
  }
  fit.angle_deg = max_angle;
  if (max_angle < o.min_angle_deg) return reject(Rejected::Angle);
  fit.mean_error_px = sum / static_cast<double>(track.size());
  fit.kept = std::move(track);
  if (why) *why = Rejected::None;
  return fit;
}

std::vector<data::ScenePoint> triangulate_scene(const std::vector<data::Camera>& cameras,
                                                const std::vector<cv::Mat>& images, const TriangulateOptions& o,
                                                TriangulateStats* stats, const std::function<bool()>& cancelled) {
  TriangulateStats st;
  const auto stop = [&] { return cancelled && cancelled(); };
  const std::size_t n = cameras.size();
  std::vector<ViewFeatures> feats(n);
  tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
    if (stop() || i >= images.size()) return;
    feats[i] = detect_features(images[i], o.max_features);
  });
  for (const auto& f : feats) st.features.push_back(static_cast<int>(f.xy.size()));
  if (stop()) return {};

  const std::vector<std::pair<int, int>> pairs = choose_pairs(cameras, o.neighbours, o.max_axis_deg);
  st.pairs = pairs.size();
  std::vector<std::vector<std::pair<int, int>>> matches(pairs.size());
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t p) {
    if (stop()) return;
    const auto [a, b] = pairs[p];
    matches[p] = match_pair(feats[static_cast<std::size_t>(a)], feats[static_cast<std::size_t>(b)],
                            fundamental(cameras[static_cast<std::size_t>(a)], cameras[static_cast<std::size_t>(b)]), o);
  });
  if (stop()) return {};

  // Tracks: connected features over all matches.
  std::vector<int> offset(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) offset[i + 1] = offset[i] + static_cast<int>(feats[i].xy.size());
  UnionFind uf(static_cast<std::size_t>(offset[n]));
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    st.matches += matches[p].size();
    for (const auto& [ia, ib] : matches[p])
      uf.unite(offset[static_cast<std::size_t>(pairs[p].first)] + ia,
               offset[static_cast<std::size_t>(pairs[p].second)] + ib);
  }
  // Tracks: the features of each connected group of two or more. unite()
  // keeps the smallest member as the root, so a group's first feature is
  // its root and tracks come in the order of their first feature, not of
  // the threads; within a track the views ascend.
  const auto total = static_cast<std::size_t>(offset[n]);
  std::vector<int> root(total), size(total, 0), track_of(total, -1);
  for (std::size_t g = 0; g < total; ++g) ++size[static_cast<std::size_t>(root[g] = uf.find(static_cast<int>(g)))];
  std::vector<std::vector<data::Observation>> tracks;
  for (std::size_t v = 0; v < n; ++v)
    for (std::size_t i = 0; i < feats[v].xy.size(); ++i) {
      const std::size_t g = static_cast<std::size_t>(offset[v]) + i;
      const auto r = static_cast<std::size_t>(root[g]);
      if (size[r] < 2) continue;
      if (g == r) {
        track_of[r] = static_cast<int>(tracks.size());
        tracks.emplace_back();
      }
      tracks[static_cast<std::size_t>(track_of[r])].push_back({static_cast<int>(v), feats[v].xy[i]});
    }
  st.tracks = tracks.size();
  for (auto& t : tracks) {
    // Two features of one view in a track cannot both be the point: that
    // view's observations are dropped, the other views keep theirs.
    std::vector<data::Observation> kept;
    for (std::size_t a = 0; a < t.size();) {
      std::size_t b = a + 1;
      while (b < t.size() && t[b].view == t[a].view) ++b;
      if (b == a + 1) kept.push_back(t[a]);
      a = b;
    }
    if (kept.size() != t.size()) ++st.conflicting;
    t = std::move(kept);
  }

  std::vector<std::optional<TrackFit>> fits(tracks.size());
  std::vector<Rejected> why(tracks.size(), Rejected::None);
  tbb::parallel_for(std::size_t{0}, tracks.size(), [&](std::size_t k) {
    if (stop()) return;
    fits[k] = triangulate_track(cameras, tracks[k], o, &why[k]);
  });
  if (stop()) return {};

  std::vector<data::ScenePoint> points;
  double track_sum = 0, error_sum = 0;
  for (std::size_t k = 0; k < fits.size(); ++k) {
    switch (why[k]) {
      case Rejected::None:
        break;
      case Rejected::TooFewViews:
        ++st.too_short;
        break;
      case Rejected::Degenerate:
        ++st.rejected_degenerate;
        break;
      case Rejected::Reprojection:
        ++st.rejected_reprojection;
        break;
      case Rejected::Angle:
        ++st.rejected_angle;
        break;
    }
    if (!fits[k]) continue;
    data::ScenePoint p;
    p.X = fits[k]->X;
    p.error = fits[k]->mean_error_px;
    p.track = fits[k]->kept;
    p.rgb = colour(images, p.track);
    track_sum += static_cast<double>(p.track.size());
    error_sum += p.error;
    points.push_back(std::move(p));
  }
  if (!points.empty()) {
    st.mean_track = track_sum / static_cast<double>(points.size());
    st.mean_error_px = error_sum / static_cast<double>(points.size());
  }
  if (stats) *stats = std::move(st);
  return points;
}

}  // namespace ibrflow::scene_triangulate
