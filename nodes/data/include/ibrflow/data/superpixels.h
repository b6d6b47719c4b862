// Per-view superpixel segmentations, depth samples and planes: the data the
// selective-IBR preprocessing nodes pass along (thesis ch. 3). One file set
// per view, so per-view work can run in parallel and be inspected alone.
//
// superpixels (DataType::Superpixels):
//   superpixels.json {"views": [{"name", "width", "height", "count", "labels", "info"}]}
//   NNNN.labels.npy  int32 [H, W], ids 0..count-1, contiguous
//   NNNN.json        {"superpixels": [{"id", "pixels", "centroid": [x, y],
//                     "bbox": [x0, y0, x1, y1] (inclusive), "mean_lab": [L, a, b],
//                     "hist": [3 x bins Lab 1-D histograms, each summing to 1],
//                     "neighbours": [ids]}]}
//   NNNN.boundaries.png  optional: the image with superpixel borders, for inspection
//                    (listed as "boundaries" in the view's index entry when present)
//   mean_lab is in CIE units (L 0..100, a and b about -128..127); the histograms bin
//   OpenCV's 8-bit Lab channels (0..255) into equal bins.
// depth_samples (DataType::DepthSamples):
//   depth_samples.json {"views": [{"name", "samples": "NNNN.samples.npy", "count",
//                       "superpixels"}]}   ("superpixels": the view's count, 0 = unknown)
//   NNNN.samples.npy float64 [N, 6]: superpixel, x px, y px, depth (camera Z), weight, flags
// planes (DataType::Planes):
//   planes.json      {"views": [{"name", "planes": "NNNN.planes.npy", "count"}]}
//   NNNN.planes.npy  float64 [K, 8]: nx, ny, nz, d (n.X + d = 0 in camera coordinates of
//                    the view), median depth, inliers, stability, flags
// Readers throw DataError naming the artifact folder and the file.
// Pixel coordinates follow the scene convention: centres at integer + 0.5.
#pragma once

#include "ibrflow/artifact.h"

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <map>
#include <string>
#include <vector>

namespace ibrflow::data {

struct Superpixel {
  int id = 0;
  int pixels = 0;
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  cv::Rect bbox;  // x, y, width, height
  Eigen::Vector3d mean_lab = Eigen::Vector3d::Zero();
  std::vector<float> hist;  // concatenated per-channel Lab histograms
  std::vector<int> neighbours;
};

struct SuperpixelView {
  std::string name;  // the scene camera's name
  cv::Mat labels;    // CV_32S
  std::vector<Superpixel> superpixels;
};

enum SampleFlags : int {
  kSampleReal = 0,       // an MVS point (or mesh depth) projected into the view
  kSampleSynthetic = 1,  // made by depth synthesis
  kSampleFromMesh = 2,
};

struct DepthSample {
  int superpixel = 0;
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  double depth = 0;
  double weight = 1;  // lower for synthetic samples
  int flags = kSampleReal;
};

struct DepthSampleView {
  std::string name;
  std::vector<DepthSample> samples;
  // The view's superpixel count, so readers can range-check ids; 0 = unknown.
  int superpixels = 0;
};

enum PlaneFlags : int {
  kPlaneNone = 0,
  kPlaneValid = 1,      // RANSAC plane passed the stability and grazing-angle tests
  kFrontoValid = 2,     // a median depth exists
  kDepthSynthetic = 4,  // the superpixel's depth came from synthesis only
};

struct SuperpixelPlane {
  Eigen::Vector3d n = Eigen::Vector3d(0, 0, 1);  // unit, camera coordinates
  double d = 0;                                  // n.X + d = 0
  double median_depth = 0;
  int inliers = 0;
  double stability = 0;  // smallest/middle singular value ratio of the inlier fit
  int flags = kPlaneNone;
};

struct PlaneView {
  std::string name;
  std::vector<SuperpixelPlane> planes;  // indexed by superpixel id
};

// Writers add one view at a time; finish() writes the index JSON.
class SuperpixelWriter {
 public:
  explicit SuperpixelWriter(ArtifactWriter& out) : out_(out) {}
  // `boundaries` (optional, 8-bit BGR) is stored as NNNN.boundaries.png.
  // Throws DataError when labels and superpixels disagree.
  void add(const SuperpixelView& v, const cv::Mat& boundaries = {});
  void finish();

 private:
  ArtifactWriter& out_;
  json views_ = json::array();
  bool finished_ = false;
};
int superpixel_view_count(const Artifact& a);
SuperpixelView read_superpixel_view(const Artifact& a, int index);

// The index entry of one view, and its label map alone: for nodes that need
// only the labels (depth samples) and not the per-superpixel features.
struct SuperpixelViewInfo {
  std::string name;
  int width = 0, height = 0;
  int count = 0;  // superpixels
};
SuperpixelViewInfo superpixel_view_info(const Artifact& a, int index);
// Camera name -> view index, for consumers that match views by name.
std::map<std::string, int> superpixel_view_index(const Artifact& a);
cv::Mat read_superpixel_labels(const Artifact& a, int index);  // CV_32S, checked ids

// One view at a time, as SuperpixelWriter: a node over 1,000 views then
// never holds every view's samples (2.3 GB, most of it fresh pages the
// kernel had to clear). Throws DataError naming the view and sample when a
// sample is bad.
class DepthSampleWriter {
 public:
  explicit DepthSampleWriter(ArtifactWriter& out);
  void add(const DepthSampleView& v);
  void finish();

 private:
  ArtifactWriter& out_;
  json views_ = json::array();
  bool finished_ = false;
};
void write_depth_samples(ArtifactWriter& out, const std::vector<DepthSampleView>& views);
std::vector<DepthSampleView> read_depth_samples(const Artifact& a);
// Views [first, last) only (last < 0: to the end), as a chunk of a per-view
// node needs them; `views` gets how many the artifact has. A range outside
// them is a DataError.
std::vector<DepthSampleView> read_depth_samples(const Artifact& a, int first, int last, int* views = nullptr);

void write_planes(ArtifactWriter& out, const std::vector<PlaneView>& views);
std::vector<PlaneView> read_planes(const Artifact& a);
// Views [first, last) only, as read_depth_samples' range.
std::vector<PlaneView> read_planes(const Artifact& a, int first, int last, int* views = nullptr);

}  // namespace ibrflow::data
