// Silhouette-to-edge matching (thesis §4.5.2, Fig. 4.7): what the
// alignment solves for and what the morph (§4.6.2) moves vertices to.
#pragma once

#include "ibrflow/pose_align/align.h"

#include <vector>

namespace ibrflow::pose_align {

// Colour histograms of the pixels inside the projected model (fore) and of
// a band of width `band` around it (back), as log probabilities
// (Laplace-smoothed), both `margin` px away from its outline: the pose may
// be off by the search reach, and pixels that near the outline are what the
// matches decide, not evidence for either side.
struct ColourModel {
  int bins = 8;
  std::vector<double> log_fore, log_back;
  // Eq. 4.5 at `p` with outward normal `n`: -log fore over `samples` pixels
  // inside (p - k n), -log back over as many outside (p + k n); pixels off
  // the image count as neither.
  double energy(const cv::Mat& bgr, const Eigen::Vector2d& p, const Eigen::Vector2d& n, int samples) const;
};
ColourModel colour_model(const cv::Mat& bgr, const cv::Mat& mask, int bins, int band, int margin);

// What one view sees of the model at the current pose.
struct ViewState {
  const ViewImage* image = nullptr;
  Raster raster;
  std::vector<ContourPoint> contour;
  ColourModel colour;
  cv::Mat contour_distance;  // CV_32F px (scaled) to the nearest silhouette pixel
  MaskGradient gradient;     // of the raster's mask: its outline's normals
};
ViewState view_state(const ViewImage& image, const std::vector<Eigen::Vector3d>& world_vertices,
                     const std::vector<Eigen::Vector3i>& faces, const AlignOptions& o);

struct EdgeMatch {
  int view = 0;
  Eigen::Vector3d X;       // the silhouette's mesh point, world, at the current pose
  Eigen::Vector2d source;  // the silhouette point (scaled px)
  Eigen::Vector2d target;  // the matched edge pixel (scaled px)
  Eigen::Vector2d normal;  // the silhouette normal there
};

// Matches of one view's silhouette: per point the two nearest edge pixels
// along the normal within `search_px` whose gradient is within `angle_deg`
// of it; of those, the one of lower colour energy, kept only if that energy
// is not above the silhouette point's own.
std::vector<EdgeMatch> match_view(const ViewState& v, int view, const AlignOptions& o, int* candidates = nullptr);

// Multi-view coherence: each match moves its mesh point to the matched
// pixel's ray at the same depth; every other view whose silhouette passes
// within vote_band_px of the point votes whether that move lowers its
// colour energy. Keeps the matches most voters (the matching view included)
// accept; `dropped` counts the others per view.
std::vector<EdgeMatch> vote(const std::vector<EdgeMatch>& matches, const std::vector<ViewState>& views,
                            const AlignOptions& o, std::vector<int>& dropped);

}  // namespace ibrflow::pose_align
