// The car detector: one linear HOG filter per viewpoint component (DPM root
// filters, Felzenszwalb et al. 2010, without parts), evaluated densely over
// an image pyramid, scores calibrated per component, non-maximum
// suppression across components.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/cad_database/hog.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/detect_cars/linear_svm.h"

#include <opencv2/core.hpp>

#include <memory>
#include <string>
#include <vector>

namespace ibrflow::detect_cars {

struct Component {
  std::string name;                 // side, diagonal, front
  double sin_min = 0, sin_max = 1;  // |sin(azimuth)| of the viewpoints it covers
  int rows = 6, cols = 12;          // cells the object fills
  int pad = 1;                      // context cells around it
  std::vector<float> w;             // (rows + 2 pad) x (cols + 2 pad) x kHogDims
  double bias = 0;
  Calibration calibration;
  int filter_rows() const { return rows + 2 * pad; }
  int filter_cols() const { return cols + 2 * pad; }
};

struct CnnNet;  // the CNN of a "cnn" model (cnn.h); opaque here so users need no libtorch headers

struct DetectorModel {
  std::string kind = "hog-svm-components";  // or "cnn"
  int cell = 8;
  std::vector<Component> components;  // for a CNN: window sizes and calibration; weights in `cnn`
  std::shared_ptr<CnnNet> cnn;
  json training = json::object();  // what it was trained on, and how well
};

// model.json + component_K.npy (float32 [rows, cols, 36]), or for a CNN
// model.json + cnn.pt.
void write_detector(ArtifactWriter& out, const DetectorModel& m);
// Throws DataError naming the artifact and field.
DetectorModel read_detector(const Artifact& a);

struct DetectOptions {
  double threshold = 0.5;     // calibrated score a box needs
  double nms_iou = 0.4;       // boxes overlapping a better one by more are dropped
  double containment = 0.7;   // boxes with more of their area inside a better one are dropped
  double min_height_px = 40;  // smallest car height searched (upsampling up to 2x)
  int levels_per_octave = 5;
  int max_detections = 100;     // per image, best first
  int border_cells = 3;         // windows may reach this far past the image (truncated cars)
  double min_visible = 0.5;     // share of a window that must lie inside the image
  bool raw = false;             // scores are SVM margins, no calibration, no threshold
  double raw_threshold = -1.0;  // with raw: margins kept
};

// Throws std::invalid_argument for an empty or non-BGR image.
std::vector<data::Detection> detect(const cv::Mat& bgr, const DetectorModel& m, const DetectOptions& o);

// The filter response of `c` at every window position of a HOG map padded by
// `border` zero cells: rows x cols = (map + 2 border - filter + 1).
cv::Mat filter_response(const cad_database::HogMap& map, const Component& c, int border);

// No 8-neighbour of (r, c) in a CV_32F response is larger: hard negatives are
// mined at peaks only, since a peak's neighbours are near-copies of it.
bool local_maximum(const cv::Mat& response, int r, int c);

}  // namespace ibrflow::detect_cars
