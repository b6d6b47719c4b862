#include "ibrflow/detect_dnn/dnn.h"

#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <map>
#include <stdexcept>

namespace ibrflow::detect_dnn {
namespace fs = std::filesystem;

namespace {

// Ultralytics' letterbox grey.
constexpr int kPadGrey = 114;

// OpenCV's messages run over several lines; the first says what failed.
std::string first_line(const std::string& s) {
  std::string t = s.substr(0, s.find_first_of("\n"));
  while (!t.empty() && std::isspace(static_cast<unsigned char>(t.back()))) t.pop_back();
  return t;
}

void check_file(const fs::path& file, const std::string& param, const std::string& what) {
  if (file.empty()) throw std::invalid_argument(param + " is empty: set it to " + what);
  std::error_code ec;
  if (!fs::exists(file, ec)) throw std::invalid_argument(param + ": no file " + file.string());
  if (!fs::is_regular_file(file, ec)) throw std::invalid_argument(param + ": " + file.string() + " is not a file");
}

std::string extension(const fs::path& file) {
  std::string e = file.extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return e;
}

// OpenCV reads a short .weights file without complaint and runs on
// uninitialised weights, so its size is checked against what the cfg's
// layers took: header, then every Convolution / BatchNorm / InnerProduct
// blob in float32.
void check_weights_size(cv::dnn::Net& net, const fs::path& file, const std::string& param) {
  std::ifstream in(file, std::ios::binary);
  std::int32_t version[3] = {0, 0, 0};
  in.read(reinterpret_cast<char*>(version), sizeof version);
  if (!in) throw std::invalid_argument(param + ": " + file.string() + " is too short for a Darknet header");
  const bool long_seen = version[0] * 10 + version[1] >= 2 && version[0] < 1000 && version[1] < 1000;
  std::uintmax_t floats = 0;
  for (const auto& name : net.getLayerNames()) {
    const cv::Ptr<cv::dnn::Layer> l = net.getLayer(net.getLayerId(name));
    if (l->type == "Convolution" || l->type == "BatchNorm" || l->type == "InnerProduct")
      for (const auto& b : l->blobs) floats += b.total();
  }
  const std::uintmax_t need = 12 + (long_seen ? 8 : 4) + 4 * floats, have = fs::file_size(file);
  if (have != need)
    throw std::invalid_argument(param + ": " + file.string() + " holds " + std::to_string(have) +
                                " bytes, but the cfg's layers take " + std::to_string(need) +
                                (have < need ? " (truncated?)" : " (the weights of another cfg?)"));
}

cv::Mat to_bgr(const cv::Mat& image) {
  if (image.empty() || image.depth() != CV_8U) throw std::invalid_argument("the image is empty or not 8-bit");
  if (image.channels() == 3) return image;
  cv::Mat bgr;
  if (image.channels() == 1)
    cv::cvtColor(image, bgr, cv::COLOR_GRAY2BGR);
  else if (image.channels() == 4)
    cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
  else
    throw std::invalid_argument("the image has " + std::to_string(image.channels()) + " channels");
  return bgr;
}

}  // namespace

data::Box InputMapping::to_image(const data::Box& b) const {
  return {(b.x0 - pad_x) / scale_x, (b.y0 - pad_y) / scale_y, (b.x1 - pad_x) / scale_x, (b.y1 - pad_y) / scale_y};
}

cv::Mat make_blob(const cv::Mat& image, const DnnOptions& o, cv::Size input, InputMapping* mapping) {
  const cv::Mat bgr = to_bgr(image);
  InputMapping m;
  cv::Mat fitted = bgr;
  if (!o.letterbox) {
    m.scale_x = input.width / double(bgr.cols);
    m.scale_y = input.height / double(bgr.rows);
  } else {
    const double s = std::min(input.width / double(bgr.cols), input.height / double(bgr.rows));
    const int w = std::clamp(static_cast<int>(std::lround(bgr.cols * s)), 1, input.width);
    const int h = std::clamp(static_cast<int>(std::lround(bgr.rows * s)), 1, input.height);
    cv::Mat resized;
    cv::resize(bgr, resized, cv::Size(w, h), 0, 0, cv::INTER_LINEAR);
    const int left = (input.width - w) / 2, top = (input.height - h) / 2;
    cv::copyMakeBorder(resized, fitted, top, input.height - h - top, left, input.width - w - left, cv::BORDER_CONSTANT,
                       cv::Scalar::all(kPadGrey));
    m = {w / double(bgr.cols), h / double(bgr.rows), double(left), double(top)};
  }
  if (mapping) *mapping = m;
  return cv::dnn::blobFromImage(fitted, o.scale, input, cv::Scalar(), o.swap_rb, false, CV_32F);
}

std::vector<data::Detection> finish_detections(const std::vector<Candidate>& candidates, const InputMapping& m,
                                               cv::Size image, const std::vector<std::string>& class_names,
                                               const std::vector<bool>& keep, const DnnOptions& o) {
  std::map<int, std::vector<data::Detection>> by_class;
  for (const Candidate& c : candidates) {
    const auto k = static_cast<std::size_t>(c.cls);
    if (c.cls < 0 || k >= keep.size() || !keep[k] || !(c.score >= o.score_threshold)) continue;
    data::Detection d;
    d.box = data::clip(m.to_image(c.box), image.width, image.height);
    if (d.box.empty()) continue;
    d.score = c.score;
    d.cls = k < class_names.size() ? class_names[k] : "class_" + std::to_string(k);
    d.truncated = data::touches_border(d.box, image.width, image.height);
    by_class[c.cls].push_back(std::move(d));
  }
  std::vector<data::Detection> out;
  for (auto& [cls, boxes] : by_class)
    for (int i : data::non_maximum_suppression(boxes, o.nms_iou)) out.push_back(boxes[static_cast<std::size_t>(i)]);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.score > b.score; });
  if (out.size() > static_cast<std::size_t>(std::max(0, o.max_detections)))
    out.resize(static_cast<std::size_t>(std::max(0, o.max_detections)));
  return out;
}

struct Network::Impl {
  cv::dnn::Net net;
  bool darknet = false;
  std::string files;  // how errors name the network
  cv::Size input;
  DnnOptions o;
  std::vector<std::string> out_names;
  std::vector<OutputLayout> layouts;
  std::vector<std::string> classes;
  std::vector<bool> keep;

  std::vector<cv::Mat> forward(const cv::Mat& blob) {
    std::vector<cv::Mat> outs;
    try {
      net.setInput(blob);
      net.forward(outs, out_names);
    } catch (const cv::Exception& e) {
      throw std::invalid_argument(files + " fails on a " + std::to_string(input.width) + "x" +
                                  std::to_string(input.height) + " input: " + first_line(e.what()));
    }
    return outs;
  }
  void read(const NetworkFiles& f);
  void find_layouts(const NetworkFiles& f);
  void choose_classes();
};

void Network::Impl::read(const NetworkFiles& f) {
  check_file(f.weights, f.weights_param, "a Darknet .weights or an .onnx file");
  const std::string ext = extension(f.weights);
  if (ext != ".weights" && ext != ".onnx")
    throw std::invalid_argument(f.weights_param + ": " + f.weights.string() +
                                " is neither a Darknet .weights nor an .onnx file");
  darknet = ext == ".weights";
  if (darknet) check_file(f.config, f.config_param, "the Darknet .cfg of " + f.weights.filename().string());
  files = darknet ? "the Darknet network (" + f.config_param + " " + f.config.string() + ", " + f.weights_param + " " +
                        f.weights.string() + ")"
                  : "the ONNX network (" + f.weights_param + " " + f.weights.string() + ")";
  try {
    net = darknet ? cv::dnn::readNetFromDarknet(f.config.string(), f.weights.string())
                  : cv::dnn::readNetFromONNX(f.weights.string());
  } catch (const cv::Exception& e) {
    throw std::invalid_argument("OpenCV cannot read " + files + ": " + first_line(e.what()));
  }
  if (net.empty()) throw std::invalid_argument("OpenCV read no layer from " + files);
  if (darknet) check_weights_size(net, f.weights, f.weights_param);
  net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  out_names = net.getUnconnectedOutLayersNames();
  // ONNX exports put the detections first; later outputs are raw heads.
  if (!darknet && out_names.size() > 1) out_names.resize(1);
  if (out_names.empty()) throw std::invalid_argument(files + " has no output");
}

// One pass on a grey input: checks the network runs and its output shapes,
// and keeps OpenCV's set-up out of the first view's time.
void Network::Impl::find_layouts(const NetworkFiles& f) {
  if (!f.classes.empty()) classes = read_class_names(f.classes, f.classes_param);
  const cv::Mat grey(input, CV_8UC3, cv::Scalar::all(kPadGrey));
  const std::vector<cv::Mat> outs = forward(make_blob(grey, o, input, nullptr));
  for (std::size_t i = 0; i < outs.size(); ++i) {
    try {
      layouts.push_back(darknet ? darknet_layout(outs[i]) : onnx_layout(outs[i], static_cast<int>(classes.size())));
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(files + ", output '" + out_names[i] + "': " + e.what());
    }
    if (layouts.back().classes != layouts.front().classes)
      throw std::invalid_argument(files + ": its outputs disagree on the number of classes (" +
                                  std::to_string(layouts.front().classes) + " and " +
                                  std::to_string(layouts.back().classes) + ")");
  }
  const int n = layouts.front().classes;
  if (!classes.empty() && static_cast<int>(classes.size()) != n)
    throw std::invalid_argument(f.classes_param + ": " + f.classes.string() + " names " +
                                std::to_string(classes.size()) + " classes, but " + files + " outputs " +
                                std::to_string(n));
  if (classes.empty())
    for (int k = 0; k < n; ++k) classes.push_back("class_" + std::to_string(k));
}

void Network::Impl::choose_classes() {
  const std::vector<std::string> wanted = split_names(o.keep_classes);
  keep.assign(classes.size(), wanted.empty());
  for (const auto& w : wanted) {
    const auto it = std::find(classes.begin(), classes.end(), w);
    if (it == classes.end()) {
      std::string list;
      for (std::size_t k = 0; k < classes.size() && k < 12; ++k) list += (k ? ", " : "") + classes[k];
      if (classes.size() > 12) list += ", ...";
      throw std::invalid_argument("param 'keep_classes': '" + w + "' is not a class of the network (" + list +
                                  "); name classes it has, set 'classes' to its names file, or leave "
                                  "keep_classes empty to keep every class");
    }
    keep[static_cast<std::size_t>(it - classes.begin())] = true;
  }
}

Network::Network(const NetworkFiles& files, const DnnOptions& o) : impl_(std::make_unique<Impl>()) {
  impl_->o = o;
  impl_->input = cv::Size(files.input_width > 0 ? files.input_width : o.input_width,
                          files.input_height > 0 ? files.input_height : o.input_height);
  impl_->read(files);
  impl_->find_layouts(files);
  impl_->choose_classes();
}

Network::~Network() = default;
Network::Network(Network&&) noexcept = default;
Network& Network::operator=(Network&&) noexcept = default;

std::vector<data::Detection> Network::detect(const cv::Mat& image) {
  Impl& n = *impl_;
  InputMapping m;
  const std::vector<cv::Mat> outs = n.forward(make_blob(image, n.o, n.input, &m));
  std::vector<Candidate> candidates;
  for (std::size_t i = 0; i < outs.size() && i < n.layouts.size(); ++i) {
    auto c = decode_output(outs[i], n.layouts[i], n.input, n.o.score_threshold);
    candidates.insert(candidates.end(), c.begin(), c.end());
  }
  return finish_detections(candidates, m, image.size(), n.classes, n.keep, n.o);
}

const std::vector<std::string>& Network::class_names() const { return impl_->classes; }
cv::Size Network::input_size() const { return impl_->input; }
std::string Network::format() const { return impl_->darknet ? "darknet" : "onnx"; }
std::string Network::layout() const {
  std::string s;
  for (const auto& l : impl_->layouts) s += (s.empty() ? "" : "; ") + l.name();
  return s;
}

}  // namespace ibrflow::detect_dnn
