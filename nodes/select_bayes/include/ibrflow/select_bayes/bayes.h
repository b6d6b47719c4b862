// MAP selection of the rendering method per superpixel (thesis §3.4,
// Eq. 3.12-3.18): for each superpixel s of each view j and each label l in
// {FPLAN, PLAN, SWARP},
//
//   log p(l | I) = sum over neighbour views i where s is visible of
//                  [log p_geom(i, l) + log p_photo(i, l)] + log p(l)   (+ const)
//
// and the label is the argmax. The choices the thesis leaves open, as made here:
//
// * Neighbours of j: the `neighbours` views i != j nearest by camera-centre
//   distance among those whose viewing direction has a positive dot product
//   with j's (the renderer blends the 4 nearest); 0 = every such view.
// * Visibility (§3.4.2: "only in viewpoints where the superpixel is visible"):
//   every view i gets a reference depth map from its own superpixels (PLAN
//   depth where the plane is valid, else the FPLAN median depth, 0 where it
//   has neither). A point of s is visible in i when it projects inside i, in
//   front, and passes the depth test against the reference depth at that
//   pixel (tolerance `visibility_tolerance`, relative to the reference):
//   `occlusion` (default) - not behind it by more than the tolerance, i.e.
//   only a surface clearly in front of the point hides it (the renderers'
//   z-test); `same_surface` - within the tolerance on either side. Where i has
//   no reference depth there is no evidence of occlusion and the point counts
//   as visible. s is scored in i when at least one and at least `min_visible`
//   of its real samples are visible; without real samples, the same fraction
//   of its (strided) pixels mapped by FPLAN (SWARP when FPLAN cannot) must
//   pass. `occlusion` is the default because the two-sided test also rejects
//   the views whose reconstruction is merely coarser there (synthesized or
//   fronto-parallel depth on slanted ground): on the synthetic street it left
//   23 % of the superpixels unscored against 9 % with the one-sided test.
// * Geometric term (Eq. 3.14, a geometric mean): the mean
//   over the real samples visible in i of log N_sigma_geom(|x_{j->i} - x_i|),
//   x_i the projection of the sample's 3-D point, x_{j->i} its image under
//   the label's map. A distance is capped at i's image diagonal, and a sample
//   the map cannot carry (behind the camera, failed solve) counts as that cap:
//   "off the image" is the worst a map can do, and it keeps every term finite.
//   Without real samples p_geom = 1 (log 0) for every label (§3.4.2.1).
// * Photometric term (Eq. 3.15): MSE over every `pixel_stride`-th pixel of s
//   between I_j(p) and I_i(map(p)) sampled bilinearly, per pixel the mean of
//   the squared differences of the three 8-bit channels (so MSE is in
//   [0, 255^2]); pixels mapping outside i or behind it are skipped; then
//   log N_sigma2(MSE), sigma2 = sigma_photo_planar for FPLAN and PLAN and
//   sigma_photo_swarp for SWARP (§3.4.2.4). When fewer than `min_mapped` of
//   the pixels map into i, or the map is not valid for camera i, the label
//   gets the worst MSE (255^2) in that view instead of being left out: leaving
//   the view out would reward a map for throwing the superpixel off-screen.
// * Impossible labels (log p = -inf): PLAN without a valid RANSAC plane or
//   without real samples (§3.4.2.1), FPLAN without a median depth, SWARP
//   without a usable warp system (no samples).
// * Prior: uniform (Eq. 3.17, the thesis' choice) or the Beta planarity prior
//   of Eq. 3.16 on PLAN only (likelihood.h).
// * Output per superpixel: the MAP label (ties to the cheaper FPLAN < PLAN <
//   SWARP), its posterior probability normalised over the three labels by
//   log-sum-exp, and per label the unnormalised log posterior
//   log p(I | l) + log p(l) in log_likelihood (kLogZero for impossible).
// * Fallback (scored in no view): FPLAN if it is possible, else SWARP if it
//   is, else kLabelNone; flag kFlagFallback; the log posteriors hold only the
//   priors and the probability is the prior's share of the label among the
//   possible ones (no evidence: posterior = prior).
#pragma once

#include "ibrflow/data/labels.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/select_bayes/likelihood.h"
#include "ibrflow/warp/superpixel_warp.h"

#include <opencv2/core.hpp>

#include <array>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace ibrflow::select_bayes {

enum class Prior { Uniform, Beta };
std::string_view to_string(Prior p);  // "uniform", "beta"
enum class Visibility { Occlusion, SameSurface };
std::string_view to_string(Visibility v);  // "occlusion", "same_surface"

// SuperpixelLabel::flags bits.
enum LabelFlags : int {
  kFlagFallback = 1,       // scored in no neighbour view: labelled by the fallback rule
  kFlagNoRealSamples = 2,  // no real sample: PLAN impossible, p_geom = 1 for the others
  kFlagNoDepth = 4,        // no depth at all: kLabelNone
  kFlagNoPlane = 8,        // no valid RANSAC plane: PLAN impossible
};

struct BayesParams {
  int neighbours = 4;                 // views scored per superpixel, 0 = all in front
  int window = 16;                    // views labelled at a time (memory); results do not depend on it
  double sigma_geom = 4.0;            // px, sigma of Eq. 3.14
  double sigma_photo_planar = 250.0;  // MSE units (8-bit^2), sigma2 for FPLAN and PLAN
  double sigma_photo_swarp = 300.0;   // MSE units, sigma2 for SWARP (larger: planar wins ties)
  Visibility visibility = Visibility::Occlusion;
  double visibility_tolerance = 0.05;  // relative depth difference of the depth test
  double min_visible = 0.5;            // fraction of samples (or pixels) visible to score a view
  int pixel_stride = 1;                // every n-th pixel of a superpixel in the MSE
  double min_mapped = 0.25;            // fraction of the strided pixels that must land in i
  Prior prior = Prior::Uniform;
  BetaPrior beta;
  warp::WarpOptions warp;
  warp::Solver solver = warp::Solver::Prefactored;
};
// Throws std::invalid_argument naming the first bad field.
void check_params(const BayesParams& p);

// One input view, as the node reads it.
struct ViewInput {
  data::Camera camera;
  data::SuperpixelView segmentation;
  data::DepthSampleView samples;
  data::PlaneView planes;
  cv::Mat image;  // 8-bit, 1, 3 or 4 channels, the camera's size
};

// A view ready for scoring: built once, read by every thread.
struct PreparedView {
  warp::SourceView source;
  std::vector<warp::SwarpSystem> swarp;  // by superpixel id
  cv::Mat image;                         // CV_32FC3
  cv::Mat reference_depth;               // CV_64F, 0 = none
  // Pixels of superpixel s: pixel_ids[pixel_start[s] .. pixel_start[s + 1]) (y * width + x).
  std::vector<int> pixel_start, pixel_ids;
  // Real samples with a positive depth, grouped the same way.
  std::vector<int> real_start;
  std::vector<data::DepthSample> real;

  const data::Camera& camera() const { return source.camera; }
  int superpixels() const { return static_cast<int>(source.superpixels.size()); }
  std::span<const int> pixels_of(int s) const;
  std::span<const data::DepthSample> real_of(int s) const;
};

// Throws std::invalid_argument naming the view when sizes or ids disagree.
PreparedView prepare_view(const ViewInput& in, const BayesParams& p);

// PLAN depth where the plane is valid, else the FPLAN median depth, else 0.
cv::Mat reference_depth(const data::Camera& cam, const cv::Mat& segmentation, const data::PlaneView& planes);

// The depth test above: a point at target pixel px with camera depth `depth`.
bool visible_in(const PreparedView& target, const Eigen::Vector2d& px, double depth, double tolerance,
                Visibility test = Visibility::Occlusion);

// Neighbour views of j (indices into cams), nearest first; `count` 0 = all.
std::vector<int> neighbour_views(std::span<const data::Camera> cams, int j, int count);

// Everything decided about one superpixel.
struct SuperpixelScore {
  std::array<double, 3> log_likelihood{kNegInf, kNegInf, kNegInf};  // sum over scored views
  std::array<double, 3> log_prior{0, 0, 0};
  std::array<bool, 3> possible{false, false, false};
  int views = 0;  // views it was scored in
  int real_samples = 0;
  int flags = 0;
};
SuperpixelScore score_superpixel(std::span<const PreparedView> views, int j, int s, std::span<const int> neighbours,
                                 const BayesParams& p);
// MAP label, probability and log posteriors of a score (see the rules above).
data::SuperpixelLabel decide(const SuperpixelScore& score);

struct Hooks {
  std::function<void(double, const std::string&)> progress;  // called under a lock
  std::function<void()> check_cancel;                        // may throw
};

// Labels every superpixel of views [first, last) (last < 0: to the end;
// TBB over views and superpixels). A view is scored in its neighbour_views,
// so those must be prepared; a view that is neither labelled nor a
// neighbour needs only its camera (a chunk over views prepares its own and
// their neighbours).
std::vector<data::LabelView> label_views(std::span<const PreparedView> views, const BayesParams& p,
                                         const Hooks& hooks = {}, int first = 0, int last = -1);

}  // namespace ibrflow::select_bayes
