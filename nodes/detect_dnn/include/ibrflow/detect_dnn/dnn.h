// A user's pretrained detector run by OpenCV DNN (CPU): a Darknet YOLO
// (.cfg + .weights) or an ONNX YOLO export. The swappable twin of the HOG
// detector of ibr.detect.cars: the same detections out.
//
// Output tensors understood (the first unconnected output for ONNX, every
// [yolo]/[region] output for Darknet):
//   Darknet   [N, 5 + C] rows: cx, cy, w, h normalised to the input,
//             objectness, class scores already multiplied by objectness
//             (OpenCV's Region layer; the cfg's `thresh` zeroes lower ones).
//   ONNX      [1, N, 5 + C] (YOLOv5/v7): cx, cy, w, h, objectness, class
//             scores; or [1, 4 + C, N] (YOLOv8): attributes first, no
//             objectness. The shorter of the two axes holds the attributes;
//             with a classes file, whether its count fits 4 + C or 5 + C
//             decides objectness (and the axis, when both are alike).
//             Coordinates are in input pixels, or normalised when every
//             centre lies within [0, 1].
//
// model.json of a trained_model artifact of kind "dnn":
//   {"kind": "dnn", "weights": file, "config": file (Darknet), "classes": file,
//    "input_width": px, "input_height": px}   files inside the artifact.
#pragma once

#include "ibrflow/artifact.h"
#include "ibrflow/data/objects.h"

#include <opencv2/core.hpp>

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace ibrflow::detect_dnn {

struct DnnOptions {
  std::string weights;               // .weights (Darknet) or .onnx
  std::string config;                // Darknet .cfg; empty for ONNX
  std::string classes;               // one name per line; empty: class_K
  std::string keep_classes = "car";  // ';'-separated; empty keeps all
  int input_width = 416, input_height = 416;
  double score_threshold = 0.5;
  double nms_iou = 0.45;   // per class
  bool letterbox = false;  // keep the aspect and pad (Ultralytics); else stretch (Darknet)
  bool swap_rb = true;     // the network takes RGB
  double scale = 1.0 / 255.0;
  int max_detections = 100;  // per view, best first
};

// The files of a network and the input size it wants (0: the options').
struct NetworkFiles {
  std::filesystem::path weights, config, classes;
  // How errors name each file: the param, or the model artifact's entry.
  std::string weights_param = "param 'weights'", config_param = "param 'config'", classes_param = "param 'classes'";
  int input_width = 0, input_height = 0;
};

// Kind "dnn" of a trained_model artifact. Throws DataError naming the
// artifact, the kind found (with what to link instead) or the missing file.
NetworkFiles read_dnn_model(const Artifact& a);
// Copies the files into `out` and writes model.json (for importers and tests).
void write_dnn_model(ArtifactWriter& out, const NetworkFiles& files);

// One name per line (trailing blank lines dropped; a blank name is class_K).
// Throws std::invalid_argument naming `param` and the file.
std::vector<std::string> read_class_names(const std::filesystem::path& file, const std::string& param);
// The ';'-separated names, trimmed, empty ones dropped.
std::vector<std::string> split_names(const std::string& list);

// How to read one output tensor.
struct OutputLayout {
  enum class Coords { Normalised, Pixels, Detect };
  bool attributes_first = false;        // [4 + C (+1), N] instead of [N, 4 + C (+1)]
  bool objectness = true;               // an objectness attribute after the box
  bool scores_have_objectness = false;  // class scores already multiplied by it (Darknet)
  Coords coords = Coords::Pixels;
  int classes = 0;
  std::string name() const;  // for the detections' info
};
// Throws std::invalid_argument naming the shape when it is none of the above.
OutputLayout darknet_layout(const cv::Mat& out);
OutputLayout onnx_layout(const cv::Mat& out, int known_classes = 0);

// A box in network-input pixels, its best class and that class's score.
struct Candidate {
  data::Box box;
  int cls = 0;
  double score = 0;
};
std::vector<Candidate> decode_output(const cv::Mat& out, const OutputLayout& layout, cv::Size input, double min_score);

// Network input -> image pixels (x_image = (x_input - pad) / scale).
struct InputMapping {
  double scale_x = 1, scale_y = 1, pad_x = 0, pad_y = 0;
  data::Box to_image(const data::Box& b) const;
};
// The blob of an 8-bit image (grey, BGR or BGRA) and how it maps back.
cv::Mat make_blob(const cv::Mat& image, const DnnOptions& o, cv::Size input, InputMapping* mapping);

// Class filter, score threshold, per-class NMS, clipping, truncation and the
// max_detections cut applied to candidates mapped into an image.
std::vector<data::Detection> finish_detections(const std::vector<Candidate>& candidates, const InputMapping& m,
                                               cv::Size image, const std::vector<std::string>& class_names,
                                               const std::vector<bool>& keep, const DnnOptions& o);

// A loaded network, checked by one forward pass at load. Not re-entrant:
// one image at a time (OpenCV DNN parallelises inside a pass).
class Network {
 public:
  // Throws std::invalid_argument naming the param and file: missing or
  // unreadable file, unknown extension, corrupt or truncated network, an
  // output of no known layout, classes that do not fit it, keep_classes
  // naming no class of the network.
  Network(const NetworkFiles& files, const DnnOptions& o);
  ~Network();
  Network(Network&&) noexcept;
  Network& operator=(Network&&) noexcept;

  std::vector<data::Detection> detect(const cv::Mat& image);

  const std::vector<std::string>& class_names() const;
  cv::Size input_size() const;
  std::string format() const;  // "darknet" or "onnx"
  std::string layout() const;  // OutputLayout::name of the outputs

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ibrflow::detect_dnn
