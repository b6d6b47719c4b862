// A simulated multi-view stereo reconstruction from ground truth, with the
// failure modes of real MVS: a surface sample becomes a point only when its
// image patch is textured and matches (NCC) in other views, so view-dependent
// paint, dark glass and cluttered leaves come out sparse, then noise and
// outliers are added.
//
// For each training view (the reference) candidate pixels lie on a jittered
// grid with `sample_density` of its pixels. A candidate with GT depth > 0 is
// the surface point X. Another training view j sees X when X projects inside
// it (patch margin included) and view j's GT depth there agrees with X's
// depth within 1 %. The 7x7 reference patch is warped into j through the
// homography of X's GT tangent plane (as PatchMatch MVS does with its
// estimated normals) and compared by NCC on luma, weighted bilaterally like
// COLMAP's (pixels unlike the centre count less, so a patch across a
// silhouette is judged on the centre's surface); view j is consistent when
// NCC >= ncc_threshold. Patches whose weighted luma standard deviation is
// below kMinPatchStd (8-bit levels) are textureless and never match. A
// candidate is kept when 1 + (consistent views) >= min_views. Matching sees
// the images with Gaussian sensor noise (image_noise levels) added.
//
// Kept candidates become points: X plus isotropic Gaussian noise of sigma
// `noise` (scene units); each is then, with probability `outlier_fraction`,
// moved along the reference ray to 0.5-0.9x or 1.1-1.6x its depth. The track
// holds the reference view and every consistent view, observed at the true
// projection of X (so reprojection errors show the noise).
//
// Coverage of material m = kept candidates of m / candidates of m (over all
// reference views), i.e. the fraction of visible surface samples that get a
// point.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/scene_synthetic/model.h"
#include "ibrflow/scene_synthetic/render.h"

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <functional>
#include <vector>

namespace ibrflow::scene_synthetic {

struct MvsParams {
  double ncc_threshold = 0.7;
  double noise = 0.005;  // scene units
  double outlier_fraction = 0.02;
  double sample_density = 0.01;  // candidates per pixel of each training view
  int min_views = 2;
  double image_noise = 1.5;   // 8-bit levels, std of the matching noise
  double colour_sigma = 8.0;  // 8-bit levels, bilateral patch weights; 0 = uniform
  std::uint32_t seed = 1;
};
inline constexpr int kPatchRadius = 3;                // 7x7 patches
inline constexpr double kMinPatchStd = 3.0;           // 8-bit levels
inline constexpr double kVisibilityTolerance = 0.01;  // relative depth

struct MaterialStats {
  std::size_t candidates = 0, kept = 0, outliers = 0;
  // The same over candidates whose whole reference patch shows this material
  // (no silhouette or material edge in it).
  std::size_t interior_candidates = 0, interior_kept = 0;
  double coverage() const { return ratio(kept, candidates); }
  double interior_coverage() const { return ratio(interior_kept, interior_candidates); }
  static double ratio(std::size_t a, std::size_t b) {
    return b ? static_cast<double>(a) / static_cast<double>(b) : 0.0;
  }
};

struct MvsResult {
  std::vector<data::ScenePoint> points;
  // Per point: material of the surface it was sampled on, whether it was made
  // an outlier, and its reference view (index into the training views).
  std::vector<std::uint8_t> material;
  std::vector<std::uint8_t> outlier;
  std::vector<std::int32_t> reference;
  std::array<MaterialStats, kMaterialCount> stats{};

  // {"materials": {"facade": {candidates, kept, outliers, coverage}, ...},
  //  "points", "outliers", "mean_track_length"}
  json stats_json() const;
};

// `views` are the training views' renders, in the order of `cameras`.
// `progress(done, total)` is called per reference view (may be empty); it
// may throw (e.g. Cancelled) to stop. Deterministic for given inputs.
MvsResult simulate_mvs(const std::vector<data::Camera>& cameras, const std::vector<ViewRender>& views,
                       const MvsParams& params, const std::function<void(int done, int total)>& progress = {});

// Throws NodeError naming the param when `views` training views are fewer than min_views.
void check_views(const MvsParams& p, int views);

// mvs_points.npy (int32 [N, 3]: material, outlier 0/1, reference view) in
// `scene`, and the coverage stats in its meta "mvs".
void write_mvs_labels(ArtifactWriter& scene, const MvsResult& m);

// The same for captures too long to hold: training views come one at a
// time, and each reference is matched against the `window` training views on
// either side of it only (along a long street, views farther apart share no
// surface), so 2 window + 1 renders are held and time is linear in views.
// With a window covering every view it gives simulate_mvs's result.
class StreamingMvs {
 public:
  StreamingMvs(const MvsParams& params, int window);
  // One chunk of a longer capture: the first view added is training view
  // `first` (its index among all of them, which tracks and random streams
  // use), and only references in [from, to) are run. Add the views of
  // [max(0, from - window), min(views, to + window)), and the result is
  // those references' share of the whole run's, in the same order.
  StreamingMvs(const MvsParams& params, int window, int first, int from, int to);
  ~StreamingMvs();
  StreamingMvs(const StreamingMvs&) = delete;
  StreamingMvs& operator=(const StreamingMvs&) = delete;
  // The next training view (index: the views added before it).
  void add(const data::Camera& camera, ViewRender render);
  // Runs the references still waiting for neighbours; throws NodeError when
  // there are fewer views than min_views.
  void finish();
  const MvsResult& result() const { return result_; }
  // The result, moved out (after finish()): a district's points need not be held twice.
  MvsResult take() { return std::move(result_); }
  // Renders held now (at most 2 window + 1).
  std::size_t held() const { return held_.size(); }

 private:
  struct Held;
  void reference(int r);

  int end() const { return first_ + added_; }  // one past the last id added

  MvsParams p_;
  int window_;
  int first_ = 0, to_;
  bool whole_;
  int added_ = 0, next_ = 0;
  std::deque<std::unique_ptr<Held>> held_;
  MvsResult result_;
};

}  // namespace ibrflow::scene_synthetic
