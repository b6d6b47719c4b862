#include "ibrflow/detect_dnn/nodes.h"

#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <optional>

namespace ibrflow {

const ParamTable<detect_dnn::DnnOptions>& detect_dnn::param_table() {
  using P = DnnOptions;
  static const auto t =
      ParamTable<P>()
          .path("weights", &P::weights,
                "the network: a Darknet .weights (with 'config') or an .onnx file; a linked 'model' replaces it")
          .group("Network")
          .path("config", &P::config, "the Darknet .cfg of 'weights'; unused for ONNX")
          .group("Network")
          .path("classes", &P::classes,
                "class names, one per line (coco.names); empty: class_0, class_1, ... (a linked model's own list "
                "wins)")
          .group("Network")
          .text("keep_classes", &P::keep_classes,
                "';'-separated class names reported, e.g. car;truck; empty keeps every class")
          .group("Network")
          .number("input_width", &P::input_width, 8, 8192, "px",
                  "network input width (a multiple of 32 for YOLO); a linked model's size wins")
          .group("Pre-processing")
          .number("input_height", &P::input_height, 8, 8192, "px",
                  "network input height (a multiple of 32 for YOLO); a linked model's size wins")
          .group("Pre-processing")
          .flag("letterbox", &P::letterbox,
                "keep the aspect ratio and pad with grey 114 (Ultralytics exports); off: stretch to the input "
                "(Darknet)")
          .group("Pre-processing")
          .flag("swap_rb", &P::swap_rb, "feed the network RGB (Darknet, Ultralytics); off: BGR")
          .group("Pre-processing")
          .number("scale", &P::scale, 0.0, 1.0, "", "multiplies the 8-bit pixel values (1/255: 0..1)")
          .group("Pre-processing")
          .number("score_threshold", &P::score_threshold, 0.0, 1.0, "probability",
                  "objectness x class score a box needs")
          .number("nms_iou", &P::nms_iou, 0.0, 1.0, "IoU",
                  "per class: boxes overlapping a better one of their class by more are dropped")
          .number("max_detections", &P::max_detections, 1, 100000, "boxes", "per view, best first");
  return t;
}

namespace {

using namespace detect_dnn;
namespace fs = std::filesystem;

NetworkFiles network_files(NodeContext& ctx, const DnnOptions& o) {
  NetworkFiles f;
  auto param_path = [&](const std::string& p) { return p.empty() ? fs::path() : ctx.resolve_path(p); };
  if (ctx.has_input("model")) {
    try {
      f = read_dnn_model(ctx.input("model"));
    } catch (const data::DataError& e) {
      throw NodeError(std::string("input 'model': ") + e.what());
    }
    if (!o.weights.empty()) ctx.log().info("the linked model's network replaces param 'weights' ({})", o.weights);
    if (f.classes.empty()) {
      f.classes = param_path(o.classes);
      f.classes_param = "param 'classes'";
    }
    return f;
  }
  if (o.weights.empty())
    throw NodeError(
        "param 'weights' is empty: set it to a Darknet .weights (with 'config') or an .onnx file, or link a "
        "'model' of kind 'dnn'");
  f.weights = param_path(o.weights);
  f.config = param_path(o.config);
  f.classes = param_path(o.classes);
  return f;
}

json network_info(const Network& net, const NetworkFiles& f, const DnnOptions& o, double load_seconds) {
  json kept = json::array();
  const auto wanted = split_names(o.keep_classes);
  for (const auto& c : net.class_names())
    if (wanted.empty() || std::find(wanted.begin(), wanted.end(), c) != wanted.end()) kept.push_back(c);
  return {{"network", f.weights.filename().string()},
          {"format", net.format()},
          {"layout", net.layout()},
          {"input", {net.input_size().width, net.input_size().height}},
          {"classes", net.class_names().size()},
          {"kept_classes", kept},
          {"letterbox", o.letterbox},
          {"score_threshold", o.score_threshold},
          {"nms_iou", o.nms_iou},
          {"seconds_load", load_seconds}};
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void run_detect(NodeContext& ctx) {
  const auto t_node = std::chrono::steady_clock::now();
  const DnnOptions o = param_table().read(ctx.params());
  const NetworkFiles files = network_files(ctx, o);
  const auto t_load = std::chrono::steady_clock::now();
  std::optional<Network> net;
  try {
    net.emplace(files, o);
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  const double load_seconds = seconds_since(t_load);
  ctx.log().info("{} network {}, {}x{} input, {} classes, outputs {}", net->format(), files.weights.filename().string(),
                 net->input_size().width, net->input_size().height, net->class_names().size(), net->layout());

  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = data::read_scene(sa);
  data::Detections out;
  out.detector = "ibr.detect.dnn";
  json seconds = json::array();
  double pixels = 0, total = 0;
  std::size_t boxes = 0;
  // One view at a time: a Net is not re-entrant, and OpenCV DNN already
  // spreads a pass over the cores.
  for (std::size_t i = 0; i < scene.cameras.size(); ++i) {
    ctx.check_cancel();
    const data::Camera& c = scene.cameras[i];
    const cv::Mat img = data::read_scene_image(sa, c);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<data::Detection> found;
    try {
      found = net->detect(img);
    } catch (const std::invalid_argument& e) {
      throw NodeError("view '" + c.name + "': " + e.what());
    }
    const double s = seconds_since(t0);
    seconds.push_back(s);
    total += s;
    pixels += double(c.width) * c.height;
    boxes += found.size();
    out.views.push_back({c.name, c.width, c.height, std::move(found)});
    ctx.progress(double(i + 1) / double(scene.cameras.size()),
                 "searched " + std::to_string(i + 1) + "/" + std::to_string(scene.cameras.size()) + " views");
  }
  out.info = network_info(*net, files, o, load_seconds);
  out.info["seconds_per_view"] = seconds;
  out.info["seconds_per_megapixel"] = pixels > 0 ? total / (pixels / 1e6) : 0.0;
  out.info["chain"] = data::chain_with(json::object(), ctx.node_id(), "ibr.detect.dnn", seconds_since(t_node));
  ctx.log().info("{} boxes in {} views, {:.3f} s per Mpixel", boxes, out.views.size(),
                 out.info.at("seconds_per_megapixel").get<double>());
  data::write_detections(ctx.output("detections"), out);
}

NodeType detect_node() {
  return NodeTypeBuilder("ibr.detect.dnn", 1)
      .label("Detect objects (DNN)")
      .category("objects")
      .doc(
          "Finds objects in every view with a pretrained detector run by OpenCV DNN on the CPU: a Darknet "
          "YOLO (.cfg + .weights, [yolo]/[region] outputs) or an ONNX YOLO export ([1, N, 5+C] with "
          "objectness, YOLOv5/v7, or [1, 4+C, N] without, YOLOv8; told apart by shape). The view is stretched "
          "or letterboxed to the input, boxes are mapped back to image pixels and clipped, per-class "
          "non-maximum suppression; boxes touching the image border are flagged truncated. Only "
          "keep_classes are reported (car by default). The network comes from the params or from a linked "
          "trained model of kind 'dnn' (model.json naming its files). Same ports as ibr.detect.cars.")
      .input("scene", DataType::Scene, "the views to search")
      .input("model", DataType::TrainedModel,
             "optional: a model of kind 'dnn' (model.json: weights, config, classes, input_width/height), "
             "replacing the network params",
             false)
      .output("detections", DataType::Detections, "per view: boxes, score (objectness x class), class, truncated")
      .params(param_table())
      .run(run_detect)
      .build();
}

}  // namespace

void register_detect_dnn_nodes(Registry& registry) { registry.add(detect_node()); }

}  // namespace ibrflow
