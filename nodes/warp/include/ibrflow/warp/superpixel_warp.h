// How one superpixel of an input (source) view moves into another camera
// (thesis §3.3): FPLAN (fronto-parallel plane at the median depth), PLAN
// (its RANSAC plane) and SWARP (Chaurasia et al. 2013: a g x g grid mesh over
// the superpixel's box, warped by least squares on the re-projections of its
// depth samples plus a shape-preserving similarity term).
//
// CPU only, double precision; the GL renderers draw the Patch this produces
// and the Bayesian labelling maps pixels and samples with map(). Everything
// about a source view is prepared once (SourceView, and for SWARP the
// prefactored systems); per target camera only the cheap part runs.
//
// Conventions: pixel centres at integer + 0.5 (scene.h); planes n.X + d = 0
// in the source camera's coordinates (superpixels.h).
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <optional>
#include <string_view>
#include <vector>

namespace ibrflow::warp {

enum class Method : int { FPLAN = 0, PLAN = 1, SWARP = 2 };
inline constexpr int kMethods = 3;
std::string_view to_string(Method m);                          // "FPLAN", "PLAN", "SWARP"
std::optional<Method> method_from_string(std::string_view s);  // case-sensitive

// per_frame: assemble and factor each superpixel's normal equations for every
// target camera (as the paper); prefactored: factor once per source view
// (the matrix does not depend on the target camera) and back-substitute.
enum class Solver { PerFrame, Prefactored };
std::string_view to_string(Solver s);  // "per_frame", "prefactored"
std::optional<Solver> solver_from_string(std::string_view s);

// The largest SWARP grid: the normal matrix is dense (2 g^2)^2 per
// superpixel, so memory grows quadratically; 16 is far beyond the paper's 3-5.
// Every node that takes a grid declares this bound.
inline constexpr int kMaxGrid = 16;

struct WarpOptions {
  int grid = 4;                   // SWARP mesh vertices per side, 2..kMaxGrid
  double shape_weight = 1.0;      // lambda_s of E = E_p + lambda_s E_s
  double synthetic_weight = 0.3;  // omega of synthetic samples (times their own weight)
  // Tikhonov pull of every vertex toward the rest mesh moved by the samples'
  // mean displacement, so 0-1 distinct samples or collinear ones still give
  // a definite warp (the pull is this times the samples' total weight, > 0).
  // Kept tiny: it biases any scaling of the superpixel toward a translation
  // (1e-3 already moves a 5 % zoom by ~0.03 px on a 24 px box).
  double regularization = 1e-6;
  double expand_px = 2.0;  // box grown by this for crack filling (the "extra pixels")
  // MVS outliers pull a least-squares warp off the surface (PLAN has RANSAC,
  // SWARP has nothing else): samples whose depth is further than this many
  // robust standard deviations (1.4826 MAD) from the superpixel's own depth
  // model (its plane where valid, else the median depth) are left out, never
  // fewer than 3 kept; 0 keeps every sample. Source-side only, so the
  // prefactored matrix still does not depend on the target camera.
  double outlier_mad = 3.0;
  // A warp whose area, relative to what the depth change between the views
  // predicts, grows or shrinks by more than this, or that folds a cell, is
  // refused (the superpixel is then not drawn from that view).
  double max_area_ratio = 4.0;
};

// One superpixel of a source view: what every method needs.
struct SuperpixelGeometry {
  cv::Rect bbox;                           // in source pixels
  data::SuperpixelPlane plane;             // from ibr.geometry.planes
  std::vector<data::DepthSample> samples;  // its samples (real and synthetic)
  int real_samples = 0;                    // of those, not kSampleSynthetic
};

// A source view prepared for warping: camera and superpixels by id.
struct SourceView {
  data::Camera camera;
  std::vector<SuperpixelGeometry> superpixels;
};

// Groups samples by superpixel and pairs them with planes and boxes; throws
// std::invalid_argument when ids or counts disagree (message says which).
SourceView make_source_view(const data::Camera& camera, const data::SuperpixelView& segmentation,
                            const data::DepthSampleView& samples, const data::PlaneView& planes);

// Camera-space map from the source camera to a target camera: X_t = R X_s + t.
struct RelativePose {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};
RelativePose relative_pose(const data::Camera& source, const data::Camera& target);

// Homography of the plane n.X + d = 0 (source camera coordinates) from source
// pixels to target pixels: H = K_t (R - t n^T / d) K_s^-1. Nullopt when d is
// (nearly) 0, i.e. the plane passes through the source centre.
std::optional<Eigen::Matrix3d> plane_homography(const data::Camera& source, const data::Camera& target,
                                                const Eigen::Vector3d& n, double d);

// A vertex as the renderers draw it. `target` is the point in the target
// camera's coordinates (z > 0 in front; GL clips the rest, so a patch that
// straddles the camera plane is still drawn correctly). `source` is the
// homogeneous source pixel (u h, v h, h): it is linear on the patch, so the
// rasteriser interpolates it perspective-correctly and the fragment shader
// divides (exact for planes).
struct PatchVertex {
  std::array<float, 3> target{};
  std::array<float, 3> source{};
};

// The mesh one superpixel is drawn with: grid x grid vertices row-major over
// the grown box (grid = 2 for the planar methods: the box's 4 corners), two
// triangles per cell, (i, i+1, i+grid) and (i+1, i+grid+1, i+grid).
struct Patch {
  int superpixel = -1;
  Method method = Method::FPLAN;
  int grid = 2;
  std::vector<PatchVertex> vertices;
};

// The prepared SWARP least-squares system of one superpixel: rest grid,
// sample barycentrics and weights, shape term; with Solver::Prefactored the
// LDLT of its normal matrix too. Immutable after construction, so one
// system is solved for many target cameras from many threads.
class SwarpSystem {
 public:
  SwarpSystem() = default;
  SwarpSystem(const SuperpixelGeometry& sp, const data::Camera& source, const WarpOptions& o, Solver solver);
  // False when the superpixel has no usable sample (nothing to warp).
  bool valid() const { return valid_; }
  int grid() const { return grid_; }
  // Warped grid vertices in target pixels and the depth the superpixel is
  // drawn at there (median target depth of its samples). False when fewer
  // than half of its samples are in front of the target camera.
  bool solve(const data::Camera& source, const data::Camera& target, std::vector<Eigen::Vector2d>& warped,
             double& depth) const;
  // The same, also fitting the inverse target depth of the samples as an
  // affine function of their target pixels (1/z = a x + b y + c, exact for
  // a plane), so the warped mesh carries a depth per vertex; a fronto-parallel
  // (0, 0, 1/depth) when fewer than 3 samples or the fit is ill-conditioned.
  bool solve(const data::Camera& source, const data::Camera& target, std::vector<Eigen::Vector2d>& warped,
             double& depth, Eigen::Vector3d& inverse_depth) const;
  // Rest grid vertices (source pixels), row-major.
  const std::vector<Eigen::Vector2d>& rest() const { return rest_; }
  // The grown box the rest grid spans (continuous source pixels).
  const cv::Rect2d& box() const { return box_; }
  // Samples that constrain the warp (finite, depth > 0, weight > 0).
  int constraints() const { return static_cast<int>(constraints_.size()); }
  Solver solver() const { return solver_; }

 private:
  friend struct SwarpAccess;  // tests
  bool plausible(const Eigen::VectorXd& x, const RelativePose& pose, const data::Camera& source,
                 const data::Camera& target) const;
  bool valid_ = false;
  int grid_ = 0;
  Solver solver_ = Solver::Prefactored;
  WarpOptions options_;
  std::vector<Eigen::Vector2d> rest_;
  // Per sample: source pixel, source depth, weight, cell vertex ids, barycentrics.
  struct Constraint {
    Eigen::Vector2d xy;
    double depth = 0, weight = 0;
    std::array<int, 3> v{};
    Eigen::Vector3d beta = Eigen::Vector3d::Zero();
  };
  std::vector<Constraint> constraints_;
  double source_median_depth_ = 0;  // of the constraints; fixed, so not redone per solve
  // One row pair of E_s per triangle and vertex rotation: vertex a in the
  // rest frame of edge (b, c), a = b + u (c - b) + v R90 (c - b).
  struct ShapeRow {
    std::array<int, 3> v{};  // a, b, c
    double u = 0, v_perp = 0;
  };
  std::vector<ShapeRow> shape_;
  cv::Rect2d box_;
  // Unknowns are interleaved: vertex k's x at 2k, y at 2k + 1.
  // M = E_p^T W E_p + lambda_s E_s^T E_s + reg W_sum I; stored for
  // Solver::Prefactored only (per_frame assembles it in every solve).
  Eigen::MatrixXd normal_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;  // prefactored only

  // M over the constraints with use[k] != 0 and the Tikhonov pull `pull`.
  Eigen::MatrixXd assemble(const std::vector<char>& use, double pull) const;
};

// A superpixel's map into one target camera with one method.
class SuperpixelMap {
 public:
  // Not valid when the method cannot render it (PLAN without a valid plane,
  // no depth at all, plane through the source centre, SWARP solve failed).
  bool valid() const { return valid_; }
  Method method() const { return method_; }
  // Target pixel and target depth of a source pixel; nullopt when it lands
  // behind the target camera (or outside the warped mesh for SWARP).
  std::optional<Eigen::Vector3d> map(const Eigen::Vector2d& source_px) const;
  // The drawable mesh over the grown box.
  Patch patch() const;

 private:
  friend SuperpixelMap map_superpixel(const SourceView&, int, Method, const data::Camera&, const SwarpSystem*, double);
  bool valid_ = false;
  int superpixel_ = -1;
  Method method_ = Method::FPLAN;
  cv::Rect2d box_;  // grown box, source pixels
  // planar
  Eigen::Vector3d n_ = Eigen::Vector3d(0, 0, 1);  // unit
  double d_ = 0;
  double centre_depth_ = 0;  // source depth of the plane at the box centre
  const data::Camera* source_ = nullptr;
  RelativePose pose_;
  data::Camera target_;
  // swarp
  int grid_ = 0;
  std::vector<Eigen::Vector2d> rest_, warped_;
  double depth_ = 0;
  // Inverse target depth as an affine function of target pixels, 1/z =
  // a x + b y + c (exact for a plane): per-vertex depth for the z-test.
  Eigen::Vector3d inverse_depth_ = Eigen::Vector3d::Zero();
  double depth_at(const Eigen::Vector2d& target_px) const;
};

// `swarp` is the superpixel's prepared system (required for Method::SWARP:
// std::invalid_argument when null; ignored otherwise). The SourceView must
// outlive the map. A superpixel id out of range throws std::invalid_argument.
//
// Planar methods (FPLAN: n = (0, 0, 1), d = -median depth, needs
// kFrontoValid and a positive median depth; PLAN: the plane row, needs
// kPlaneValid) are not valid when the plane passes through the source centre
// or is seen at more than 88 degrees through the box centre. Their box is
// the bbox grown by `expand_px` (the 5-argument form uses WarpOptions'
// default); SWARP's box is its system's.
//
// patch() of a planar map: where a corner ray misses the plane (parallel or
// behind the source) or meets it beyond 100 x the box centre's depth, that
// corner takes the box centre's depth (a fronto-parallel fallback), so the
// quad stays finite and drawable. An invalid map gives a patch without
// vertices.
SuperpixelMap map_superpixel(const SourceView& view, int superpixel, Method method, const data::Camera& target,
                             const SwarpSystem* swarp);
SuperpixelMap map_superpixel(const SourceView& view, int superpixel, Method method, const data::Camera& target,
                             const SwarpSystem* swarp, double expand_px);

// LDLT factorisations of SWARP normal matrices so far in this process, on
// every thread: per_frame factors once per solve, prefactored once per system
// (and again in a solve only when samples behind the target drop out), so a
// test or a timing can tell the two solvers' work apart.
long swarp_factorizations();

// All SWARP systems of a view, built in parallel (TBB); index = superpixel id.
std::vector<SwarpSystem> prepare_swarp(const SourceView& view, const WarpOptions& o, Solver solver);

}  // namespace ibrflow::warp
