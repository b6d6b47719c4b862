#include "ibrflow/scene_synthetic/mvs.h"

#include "ibrflow/data/npy.h"

#include "ibrflow/node.h"
#include "ibrflow/scene_synthetic/rng.h"

#include <Eigen/Dense>
#include <tbb/parallel_for.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

namespace ibrflow::scene_synthetic {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr int kPatch = 2 * kPatchRadius + 1;
constexpr int kPatchPixels = kPatch * kPatch;

// Luma in 8-bit levels plus the sensor noise that matching sees.
cv::Mat matching_image(const cv::Mat& bgr, double noise, Rng rng) {
  cv::Mat out(bgr.size(), CV_32F);
  for (int y = 0; y < bgr.rows; ++y) {
    const auto* s = bgr.ptr<cv::Vec3b>(y);
    auto* d = out.ptr<float>(y);
    for (int x = 0; x < bgr.cols; ++x)
      d[x] = static_cast<float>(0.114 * s[x][0] + 0.587 * s[x][1] + 0.299 * s[x][2] +
                                (noise > 0 ? rng.normal(0, noise) : 0.0));
  }
  return out;
}

// Bilinear sample at continuous pixel position (x, y), pixel centres at
// integer + 0.5; false outside the image.
bool sample(const cv::Mat& img, double x, double y, double& v) {
  const double fx = x - 0.5, fy = y - 0.5;
  const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
  if (x0 < 0 || y0 < 0 || x0 + 1 >= img.cols || y0 + 1 >= img.rows) return false;
  const double ax = fx - x0, ay = fy - y0;
  const float* r0 = img.ptr<float>(y0);
  const float* r1 = img.ptr<float>(y0 + 1);
  v = (1 - ay) * ((1 - ax) * r0[x0] + ax * r0[x0 + 1]) + ay * ((1 - ax) * r1[x0] + ax * r1[x0 + 1]);
  return true;
}

// Whether view `cam`'s GT depth agrees with camera depth z at pixel q: any
// of the four pixels around q, so steep surfaces are not missed.
bool visible(const cv::Mat& depth, const Vector2d& q, double z) {
  const int x0 = static_cast<int>(std::floor(q.x() - 0.5)), y0 = static_cast<int>(std::floor(q.y() - 0.5));
  for (int dy = 0; dy < 2; ++dy)
    for (int dx = 0; dx < 2; ++dx) {
      const int x = x0 + dx, y = y0 + dy;
      if (x < 0 || y < 0 || x >= depth.cols || y >= depth.rows) continue;
      const double d = depth.at<float>(y, x);
      if (d > 0 && std::abs(d - z) < kVisibilityTolerance * z) return true;
    }
  return false;
}

using Patch = std::array<double, kPatchPixels>;

// Bilateral weights of the reference patch, as COLMAP's PatchMatch uses:
// pixels whose luma differs from the centre's count less, so a patch that
// straddles a silhouette or a material edge is judged mostly on the surface
// its centre lies on. sigma <= 0: uniform weights.
Patch bilateral_weights(const Patch& a, double sigma) {
  Patch w;
  const double c = a[kPatchPixels / 2];
  for (int i = 0; i < kPatchPixels; ++i)
    w[static_cast<std::size_t>(i)] = sigma > 0 ? std::exp(-(a[static_cast<std::size_t>(i)] - c) *
                                                          (a[static_cast<std::size_t>(i)] - c) / (2 * sigma * sigma))
                                               : 1.0;
  return w;
}

struct Moments {
  double mean_a = 0, mean_b = 0, var_a = 0, var_b = 0, cov = 0;
};

Moments moments(const Patch& a, const Patch& b, const Patch& w) {
  Moments m;
  double sw = 0;
  for (std::size_t i = 0; i < a.size(); ++i) sw += w[i], m.mean_a += w[i] * a[i], m.mean_b += w[i] * b[i];
  m.mean_a /= sw, m.mean_b /= sw;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double da = a[i] - m.mean_a, db = b[i] - m.mean_b;
    m.var_a += w[i] * da * da, m.var_b += w[i] * db * db, m.cov += w[i] * da * db;
  }
  m.var_a /= sw, m.var_b /= sw, m.cov /= sw;
  return m;
}

double ncc(const Patch& a, const Patch& b, const Patch& w) {
  const Moments m = moments(a, b, w);
  // A flat target patch matches nothing.
  if (m.var_b < 1e-6 || m.var_a <= 0) return -1;
  return m.cov / std::sqrt(m.var_a * m.var_b);
}

struct ViewData {
  const data::Camera* cam;
  const ViewRender* render;
  cv::Mat luma;
  Matrix3d K, Kinv;
  int id = 0;  // index among all training views: tracks and random streams use it
};

ViewData view_data(const data::Camera& cam, const ViewRender& r, int id, const MvsParams& p) {
  if (r.depth.cols != cam.width || r.depth.rows != cam.height)
    throw std::invalid_argument("simulate_mvs: render " + std::to_string(id) + " does not match its camera size");
  ViewData v;
  v.cam = &cam;
  v.render = &r;
  v.id = id;
  v.luma = matching_image(r.rgb, p.image_noise, Rng(p.seed, 500u + static_cast<std::uint32_t>(id)));
  v.K = cam.K();
  v.Kinv = v.K.inverse();
  return v;
}

struct RefResult {
  std::vector<data::ScenePoint> points;
  std::vector<std::uint8_t> material, outlier;
  std::array<MaterialStats, kMaterialCount> stats{};
};

void check_density(const MvsParams& p) {
  if (!(p.sample_density > 0 && p.sample_density <= 1))
    throw NodeError("MVS sample density " + std::to_string(p.sample_density) + " is outside (0, 1]");
}

void append(MvsResult& res, RefResult&& pr, int reference) {
  for (std::size_t i = 0; i < pr.points.size(); ++i) {
    res.points.push_back(std::move(pr.points[i]));
    res.material.push_back(pr.material[i]);
    res.outlier.push_back(pr.outlier[i]);
    res.reference.push_back(reference);
  }
  for (int m = 0; m < kMaterialCount; ++m) {
    auto& s = res.stats[static_cast<std::size_t>(m)];
    const auto& q = pr.stats[static_cast<std::size_t>(m)];
    s.candidates += q.candidates, s.kept += q.kept, s.outliers += q.outliers;
    s.interior_candidates += q.interior_candidates, s.interior_kept += q.interior_kept;
  }
}

class Simulator {
 public:
  Simulator(const std::vector<ViewData>& v, const MvsParams& p) : views_(v), p_(p) {}

  RefResult run(int r) const {
    RefResult out;
    const ViewData& ref = views_[static_cast<std::size_t>(r)];
    // Separate streams, so that where candidates lie does not depend on
    // which earlier ones were kept.
    Rng grid(p_.seed, 1000u + static_cast<std::uint32_t>(ref.id));
    Rng rng(p_.seed, 100000u + static_cast<std::uint32_t>(ref.id));
    const double step = std::max(1.0, 1.0 / std::sqrt(p_.sample_density));
    const int w = ref.cam->width, h = ref.cam->height, m = kPatchRadius + 1;
    // The grid covers the pixels whose patch fits in the image.
    const int nx = static_cast<int>(std::floor((w - 2 * m) / step));
    const int ny = static_cast<int>(std::floor((h - 2 * m) / step));
    for (int gy = 0; gy < ny; ++gy)
      for (int gx = 0; gx < nx; ++gx) {
        const int x = m + static_cast<int>((gx + grid.uniform()) * step);
        const int y = m + static_cast<int>((gy + grid.uniform()) * step);
        candidate(r, std::min(x, w - m - 1), std::min(y, h - m - 1), rng, out);
      }
    return out;
  }

 private:
  void candidate(int r, int x, int y, Rng& rng, RefResult& out) const {
    const ViewData& ref = views_[static_cast<std::size_t>(r)];
    const float d = ref.render->depth.at<float>(y, x);
    if (!(d > 0)) return;
    const std::uint8_t mat = ref.render->material.at<std::uint8_t>(y, x);
    MaterialStats& st = out.stats[mat < kMaterialCount ? mat : 0];
    ++st.candidates;
    const Vector2d p(x + 0.5, y + 0.5);
    const Vector3d ray = ref.Kinv * Vector3d(p.x(), p.y(), 1.0);
    const Vector3d xc = ray * d;
    const Vector3d X = ref.cam->R.transpose() * (xc - ref.cam->t);
    const cv::Vec3f nw = ref.render->normal.at<cv::Vec3f>(y, x);
    const Vector3d nc = ref.cam->R * Vector3d(nw[0], nw[1], nw[2]);
    const double dp = nc.dot(xc);
    // Seen at more than ~84 deg from the normal: no patch to match.
    if (!(std::abs(nc.dot(ray.normalized())) > 0.1) || !(std::abs(dp) > 1e-9)) return;

    bool interior = true;
    for (int dy = -kPatchRadius; dy <= kPatchRadius; ++dy)
      for (int dx = -kPatchRadius; dx <= kPatchRadius; ++dx)
        interior = interior && ref.render->material.at<std::uint8_t>(y + dy, x + dx) == mat;
    st.interior_candidates += interior;

    Patch a{};
    for (int i = 0, dy = -kPatchRadius; dy <= kPatchRadius; ++dy)
      for (int dx = -kPatchRadius; dx <= kPatchRadius; ++dx, ++i)
        a[static_cast<std::size_t>(i)] = ref.luma.at<float>(y + dy, x + dx);
    const Patch wt = bilateral_weights(a, p_.colour_sigma);
    if (std::sqrt(moments(a, a, wt).var_a) < kMinPatchStd) return;  // textureless

    std::vector<data::Observation> track{{ref.id, p}};
    std::vector<const data::Camera*> seen{ref.cam};
    for (std::size_t j = 0; j < views_.size(); ++j) {
      if (static_cast<int>(j) == r) continue;
      const ViewData& v = views_[j];
      Vector2d q;
      double z = 0;
      if (!v.cam->project(X, q, &z)) continue;
      if (q.x() < kPatchRadius + 1 || q.y() < kPatchRadius + 1 || q.x() > v.cam->width - kPatchRadius - 1 ||
          q.y() > v.cam->height - kPatchRadius - 1)
        continue;
      if (!visible(v.render->depth, q, z)) continue;
      // Homography of X's tangent plane from the reference into view j.
      const Matrix3d Rrel = v.cam->R * ref.cam->R.transpose();
      const Vector3d trel = v.cam->t - Rrel * ref.cam->t;
      const Matrix3d H = v.K * (Rrel + trel * nc.transpose() / dp) * ref.Kinv;
      Patch b{};
      bool inside = true;
      for (int i = 0, dy = -kPatchRadius; dy <= kPatchRadius && inside; ++dy)
        for (int dx = -kPatchRadius; dx <= kPatchRadius && inside; ++dx, ++i) {
          const Vector3d hq = H * Vector3d(p.x() + dx, p.y() + dy, 1.0);
          inside = hq.z() > 0 && sample(v.luma, hq.x() / hq.z(), hq.y() / hq.z(), b[static_cast<std::size_t>(i)]);
        }
      if (inside && ncc(a, b, wt) >= p_.ncc_threshold) {
        track.push_back({v.id, q});
        seen.push_back(v.cam);
      }
    }
    if (static_cast<int>(track.size()) < p_.min_views) return;

    ++st.kept;
    st.interior_kept += interior;
    data::ScenePoint pt;
    pt.X = X + p_.noise * Vector3d(rng.normal(), rng.normal(), rng.normal());
    bool is_outlier = false;
    if (rng.chance(p_.outlier_fraction)) {
      // Wrong depth along the reference ray, as a bad match would give.
      const double f = rng.chance(0.5) ? rng.uniform(0.5, 0.9) : rng.uniform(1.1, 1.6);
      const Vector3d C = ref.cam->centre();
      pt.X = C + f * (pt.X - C);
      is_outlier = true;
      ++st.outliers;
    }
    const cv::Vec3b bgr = ref.render->rgb.at<cv::Vec3b>(y, x);
    pt.rgb = {bgr[2], bgr[1], bgr[0]};
    double err = 0;
    for (std::size_t k = 0; k < track.size(); ++k) {
      Vector2d q;
      if (seen[k]->project(pt.X, q)) err += (q - track[k].xy).norm();
    }
    pt.error = err / static_cast<double>(track.size());
    pt.track = std::move(track);
    out.points.push_back(std::move(pt));
    out.material.push_back(mat);
    out.outlier.push_back(is_outlier ? 1 : 0);
  }

  const std::vector<ViewData>& views_;
  const MvsParams& p_;
};

}  // namespace

void check_views(const MvsParams& p, int views) {
  if (p.min_views > views)
    throw NodeError("MVS needs " + std::to_string(p.min_views) + " consistent views ('mvs_min_views') but there are " +
                    std::to_string(views) + " training views; lower 'mvs_min_views' or raise 'heldout_every'");
}

json MvsResult::stats_json() const {
  json mats = json::object();
  std::size_t obs = 0, n_out = 0;
  for (int m = 1; m < kMaterialCount; ++m) {
    const auto& s = stats[static_cast<std::size_t>(m)];
    mats[material_name(m)] = {{"id", m},
                              {"candidates", s.candidates},
                              {"kept", s.kept},
                              {"outliers", s.outliers},
                              {"coverage", s.coverage()},
                              {"interior_candidates", s.interior_candidates},
                              {"interior_kept", s.interior_kept},
                              {"interior_coverage", s.interior_coverage()}};
  }
  for (const auto& p : points) obs += p.track.size();
  for (auto o : outlier) n_out += o;
  return {{"points", points.size()},
          {"outliers", n_out},
          {"mean_track_length", points.empty() ? 0.0 : static_cast<double>(obs) / static_cast<double>(points.size())},
          {"materials", mats}};
}

MvsResult simulate_mvs(const std::vector<data::Camera>& cameras, const std::vector<ViewRender>& renders,
                       const MvsParams& p, const std::function<void(int, int)>& progress) {
  if (cameras.size() != renders.size())
    throw std::invalid_argument("simulate_mvs: " + std::to_string(cameras.size()) + " cameras but " +
                                std::to_string(renders.size()) + " renders");
  check_views(p, static_cast<int>(cameras.size()));
  check_density(p);
  std::vector<ViewData> views(cameras.size());
  tbb::parallel_for(std::size_t{0}, views.size(),
                    [&](std::size_t i) { views[i] = view_data(cameras[i], renders[i], static_cast<int>(i), p); });

  const Simulator sim(views, p);
  const int n = static_cast<int>(views.size());
  std::vector<RefResult> per(views.size());
  std::atomic<int> done{0};
  const auto caller = std::this_thread::get_id();
  // Progress (which may throw to cancel) only from the calling thread.
  tbb::parallel_for(0, n, [&](int r) {
    per[static_cast<std::size_t>(r)] = sim.run(r);
    const int d = ++done;
    if (progress && std::this_thread::get_id() == caller) progress(d, n);
  });
  if (progress) progress(n, n);

  MvsResult res;
  for (int r = 0; r < n; ++r) append(res, std::move(per[static_cast<std::size_t>(r)]), r);
  return res;
}

struct StreamingMvs::Held {
  data::Camera camera;
  ViewRender render;
  ViewData data;
};

StreamingMvs::StreamingMvs(const MvsParams& p, int window)
    : p_(p), window_(window), to_(std::numeric_limits<int>::max()), whole_(true) {
  if (window < 1) throw std::invalid_argument("StreamingMvs: window " + std::to_string(window) + " < 1");
  check_density(p);
}

StreamingMvs::StreamingMvs(const MvsParams& p, int window, int first, int from, int to) : StreamingMvs(p, window) {
  if (first < 0 || from < first || to < from)
    throw std::invalid_argument("StreamingMvs: references [" + std::to_string(from) + ", " + std::to_string(to) +
                                ") from view " + std::to_string(first));
  first_ = first, next_ = from, to_ = to, whole_ = false;
}

StreamingMvs::~StreamingMvs() = default;

void write_mvs_labels(ArtifactWriter& scene, const MvsResult& m) {
  std::vector<std::int32_t> labels;
  labels.reserve(3 * m.points.size());
  for (std::size_t i = 0; i < m.points.size(); ++i)
    labels.insert(labels.end(), {m.material[i], m.outlier[i], m.reference[i]});
  data::write_npy<std::int32_t>(scene.path("mvs_points.npy"), {m.points.size(), 3}, labels.data());
  scene.meta()["mvs"] = m.stats_json();
}

void StreamingMvs::add(const data::Camera& camera, ViewRender render) {
  auto h = std::make_unique<Held>();
  h->camera = camera;
  h->render = std::move(render);
  h->data = view_data(h->camera, h->render, first_ + added_++, p_);
  held_.push_back(std::move(h));
  // Reference r needs the views up to r + window.
  while (next_ < to_ && next_ + window_ < end()) reference(next_++);
}

void StreamingMvs::finish() {
  // A chunk's caller checks the capture's count: the chunk sees only its part.
  if (whole_) check_views(p_, added_);
  while (next_ < std::min(to_, end())) reference(next_++);
}

void StreamingMvs::reference(int r) {
  // held_ covers views [end() - held_.size(), end()).
  const int first = end() - static_cast<int>(held_.size());
  const int lo = std::max(first, r - window_), hi = std::min(end() - 1, r + window_);
  std::vector<ViewData> views;
  for (int i = lo; i <= hi; ++i) views.push_back(held_[static_cast<std::size_t>(i - first)]->data);
  const Simulator sim(views, p_);
  append(result_, sim.run(r - lo), r);
  // Views before r + 1 - window are no reference's neighbour any more.
  while (!held_.empty() && end() - static_cast<int>(held_.size()) < r + 1 - window_) held_.pop_front();
}

}  // namespace ibrflow::scene_synthetic
