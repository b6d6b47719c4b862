#include "ibrflow/detect_cars/nodes.h"

#include "ibrflow/detect_cars/cnn.h"
#include "ibrflow/cad_database/database.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/view_batches.h"
#include "ibrflow/gl/context.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <map>

namespace ibrflow {

const ParamTable<detect_cars::TrainOptions>& detect_cars::train_param_table() {
  using P = TrainOptions;
  static const auto t =
      ParamTable<P>()
          .choice("classifier", &P::classifier, {{"hog_svm", Classifier::kHogSvm}, {"cnn", Classifier::kCnn}},
                  "hog_svm: one HOG filter per component by a linear SVM; cnn: a small convolutional network "
                  "(libtorch, CPU) with one linear head per component over its learned features")
          .number("components", &P::components, 1, 3, "filters",
                  "viewpoint components, one filter each: 3 = side / diagonal / front-back, 2 = side / oblique, 1 = "
                  "one filter for every view")
          .number("cells_high", &P::cells_high, 3, 16, "cells", "HOG filter height in 8-px cells the car fills")
          .enabled_if("classifier", {"hog_svm"})
          .number("pad", &P::pad, 0, 4, "cells", "context cells around the car in each filter")
          .number("samples_per_render", &P::samples_per_render, 1, 20, "samples",
                  "jittered positives made from each database render")
          .group("Training set")
          .number("example_samples", &P::example_samples, 1, 1000, "samples",
                  "jittered positives made from each whole car of the 'examples' views")
          .group("Training set")
          .number("negatives", &P::negatives, 10, 1000000, "windows", "random background windows per component")
          .group("Training set")
          .number("mining_rounds", &P::mining_rounds, 0, 10, "rounds", "hard-negative mining rounds")
          .group("Training set")
          .number("hard_per_image", &P::hard_per_image, 1, 10000, "windows",
                  "hard negatives kept per background image, round and component")
          .group("Training set")
          .number("C", &P::C, 1e-6, 1e3, "", "SVM penalty of a margin violation")
          .enabled_if("classifier", {"hog_svm"})
          .number("cnn_cells_high", &P::cnn_cells_high, 2, 16, "cells", "CNN window height in 8-px cells the car fills")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_channels", &P::cnn_channels, 4, 256, "channels",
                  "width of the CNN: its layers have channels/2, channels, 2 channels, 2 channels; wider: "
                  "slower, more capacity")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_epochs", &P::cnn_epochs, 1, 1000, "epochs",
                  "passes over fresh positives before the first mining round")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_mining_epochs", &P::cnn_mining_epochs, 0, 1000, "epochs", "passes after each mining round")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_learning_rate", &P::cnn_learning_rate, 1e-6, 1.0, "",
                  "Adam step size at the start of each stage")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_lr_floor", &P::cnn_lr_floor, 0.0, 1.0, "fraction",
                  "step size at the end of each stage (before and after each mining round), as a fraction of "
                  "cnn_learning_rate, reached along a cosine; 1 = constant")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("cnn_average", &P::cnn_average, 0.0, 0.9999, "decay",
                  "the network that mines and ships is an exponential moving average of the weights over steps "
                  "with this decay per step (0.99: about the last 100 batches; the first steps decay less, so a short "
                  "training is not averaged with its random start); 0 = the last step's weights")
          .group("CNN")
          .enabled_if("classifier", {"cnn"})
          .number("truncation", &P::truncation, 0.0, 1.0, "probability",
                  "a CNN positive is cut by a simulated image border (cars cut by the frame)")
          .group("Augmentation")
          .enabled_if("classifier", {"cnn"})
          .number("occlusion", &P::occlusion, 0.0, 1.0, "probability", "a positive gets an occluder")
          .group("Augmentation")
          .number("blur", &P::blur, 0.0, 1.0, "probability", "a positive is blurred")
          .group("Augmentation")
          .number("recolour", &P::recolour, 0.0, 1.0, "probability", "a positive's paint gets a random hue")
          .group("Augmentation")
          .number("street_backgrounds", &P::street_backgrounds, 0, 1000, "streets",
                  "procedural car-free streets rendered as backgrounds (two views each; seeds 1000+)")
          .group("Backgrounds")
          .number("clutter_backgrounds", &P::clutter_backgrounds, 0, 1000, "images",
                  "procedural clutter images (mosaics, rectangles, lines, noise) added as backgrounds")
          .group("Backgrounds")
          .number("background_width", &P::background_width, 64, 4096, "px",
                  "width of the street and clutter backgrounds")
          .group("Backgrounds")
          .number("background_height", &P::background_height, 64, 4096, "px",
                  "height of the street and clutter backgrounds")
          .group("Backgrounds")
          .path("backgrounds", &P::backgrounds,
                "optional folder of car-free images (PNG/JPEG, searched recursively), e.g. the textures of a street "
                "model; its content is the cache key")
          .group("Backgrounds")
          .number("seed", &P::seed, 0, 4294967295.0, "", "seed of the sampling and augmentation");
  return t;
}

const ParamTable<detect_cars::DetectOptions>& detect_cars::detect_param_table() {
  using P = DetectOptions;
  static const auto t =
      ParamTable<P>()
          .number("threshold", &P::threshold, 0.0, 1.0, "probability", "calibrated score a box needs")
          .number("nms_iou", &P::nms_iou, 0.0, 1.0, "IoU", "boxes overlapping a better one by more are dropped")
          .number("containment", &P::containment, 0.0, 1.0, "fraction",
                  "boxes with more of their area inside a better box are dropped (parts of a car)")
          .number("min_height_px", &P::min_height_px, 4.0, 10000.0, "px",
                  "smallest car height searched (images are upsampled at most 2x)")
          .number("levels_per_octave", &P::levels_per_octave, 1, 16, "levels",
                  "pyramid levels per halving of the image; more: finer scales, slower")
          .number("max_detections", &P::max_detections, 1, 10000, "boxes", "per view, best first")
          .number("border_cells", &P::border_cells, 0, 20, "cells",
                  "how far windows may reach past the image, to find cars cut by its border")
          .number("min_visible", &P::min_visible, 0.0, 1.0, "fraction",
                  "share of a window that must lie inside the image: cars cut by the border show at least this "
                  "much of themselves");
  return t;
}

namespace {

using namespace detect_cars;

// The views of input 'examples' with their cars from 'examples_truth'. A
// car is a positive when it is neither cut by the border nor mostly hidden
// (visible box at least 70 % of its amodal box) nor under 24 px high.
std::vector<SceneExample> read_examples(NodeContext& ctx) {
  const bool scene = ctx.has_input("examples"), truth = ctx.has_input("examples_truth");
  if (scene != truth)
    throw NodeError(std::string("input '") + (scene ? "examples_truth" : "examples") +
                    "' is not linked: examples need both their views and their ground truth");
  std::vector<SceneExample> out;
  if (!scene) return out;
  const Artifact& sa = ctx.input("examples");
  const data::Scene sc = data::read_scene(sa);
  const data::TruthObjects t = data::read_truth_objects(ctx.input("examples_truth"));
  std::map<int, const data::TruthObject*> by_id;
  for (const auto& o : t.objects) by_id[o.id] = &o;
  int cars = 0;
  for (const auto& cam : sc.cameras) {
    ctx.check_cancel();
    const auto it = t.views.find(cam.name);
    if (it == t.views.end())
      throw NodeError("input 'examples_truth' has no view '" + cam.name + "' of input 'examples'");
    SceneExample e;
    e.image = data::read_scene_image(sa, cam);
    for (const auto& v : it->second) {
      ExampleCar c;
      c.box = v.box;
      const auto obj = by_id.find(v.id);
      if (obj != by_id.end()) {
        const Eigen::Matrix4d& M = obj->second->model_to_world;
        const Eigen::Matrix3d R = M.block<3, 3>(0, 0) / std::max(obj->second->scale, 1e-12);
        const Eigen::Vector3d d = R.transpose() * (cam.centre() - M.block<3, 1>(0, 3));
        c.abs_sin = std::abs(d.y()) / std::max(std::hypot(d.x(), d.y()), 1e-12);
      }
      c.whole = obj != by_id.end() && !v.truncated && v.box.height() >= 24 && v.box.area() >= 0.7 * v.amodal.area();
      cars += c.whole;
      e.cars.push_back(c);
    }
    out.push_back(std::move(e));
  }
  ctx.log().info("{} example views with {} whole cars from input 'examples'", out.size(), cars);
  return out;
}

NodeType train_node() {
  return NodeTypeBuilder("ibr.detect.train", 1)
      .label("Train car detector")
      .category("objects")
      .doc(
          "Trains the car detector of ibr.detect.cars offline from the CAD database: each render composited "
          "over car-free backgrounds (procedural streets without their car, and any folder of images) with "
          "scale, position, colour, blur and occlusion jitter and mirroring; per viewpoint component (side / "
          "diagonal / front-back) either one HOG filter by a linear SVM (DPM root filters, dual coordinate "
          "descent) or one linear head of a small CNN over learned features (classifier cnn, libtorch), with "
          "hard-negative mining, margins calibrated to probabilities (Platt). Cached like any node: scenes "
          "reuse the model.")
      .input("database", DataType::ModelDatabase, "the CAD models and their renders")
      .input("backgrounds", DataType::Scene,
             "optional: views without cars (e.g. the street photographed or rendered without them), added to the "
             "backgrounds",
             false)
      .input("examples", DataType::Scene,
             "optional: rendered views with cars (ibr.scene.assets of a stretch or seed never scored), with "
             "'examples_truth': their whole cars are positives in context, and for the CNN the windows around "
             "them hard negatives",
             false)
      .input("examples_truth", DataType::DepthMaps, "the ground truth of 'examples' (its cars' boxes and poses)", false)
      .output("model", DataType::TrainedModel,
              "model.json (kind, components, calibration, training record) + component_K.npy HOG filters or "
              "cnn.pt")
      .params(train_param_table())
      .run([](NodeContext& ctx) {
        const TrainOptions o = train_param_table().read(ctx.params());
        const cad_database::Database db = cad_database::read_database(ctx.input("database"));
        std::vector<cv::Mat> bgs;
        ctx.progress(0.0, "backgrounds");
        if (o.street_backgrounds > 0) {
          try {
            bgs = street_backgrounds(o.street_backgrounds, o.background_width, o.background_height);
          } catch (const gl::GlError& e) {
            throw NodeError(std::string("street backgrounds render with headless OpenGL 4.5 (EGL): ") + e.what());
          }
        }
        if (o.clutter_backgrounds > 0) {
          auto clutter = clutter_backgrounds(o.clutter_backgrounds, o.background_width, o.background_height, o.seed);
          bgs.insert(bgs.end(), std::make_move_iterator(clutter.begin()), std::make_move_iterator(clutter.end()));
        }
        if (!o.backgrounds.empty()) {
          const auto folder = ctx.resolve_path(o.backgrounds);
          if (!std::filesystem::is_directory(folder))
            throw NodeError("param 'backgrounds': " + folder.string() + " is not a folder");
          std::vector<std::string> skipped;
          auto more = folder_backgrounds(folder, &skipped);
          for (const auto& s : skipped) ctx.log().warn("background {} is not a readable image of 32 px or more", s);
          if (more.empty()) throw NodeError("param 'backgrounds': no readable image in " + folder.string());
          ctx.log().info("{} background images from {}", more.size(), folder.string());
          bgs.insert(bgs.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
        }
        if (ctx.has_input("backgrounds")) {
          const Artifact& ba = ctx.input("backgrounds");
          const data::Scene bs = data::read_scene(ba);
          for (const auto& c : bs.cameras) {
            ctx.check_cancel();
            bgs.push_back(data::read_scene_image(ba, c));
          }
          ctx.log().info("{} background views from input 'backgrounds'", bs.cameras.size());
        }
        if (bgs.empty())
          throw NodeError(
              "no backgrounds: set street_backgrounds or clutter_backgrounds > 0, or a 'backgrounds' folder of "
              "car-free "
              "images, or link car-free views to input 'backgrounds'");
        const std::vector<SceneExample> examples = read_examples(ctx);
        DetectorModel m;
        const auto progress = [&](double f, const std::string& msg) {
          ctx.check_cancel();
          ctx.progress(f, msg);
        };
        try {
          m = o.classifier == Classifier::kCnn ? train_cnn_detector(db, bgs, o, progress, examples)
                                               : train_detector(db, bgs, o, progress, examples);
        } catch (const std::invalid_argument& e) {
          throw NodeError(e.what());
        }
        for (const auto& c : m.training.at("components"))
          ctx.log().info("component {}: {}x{} cells, {} positives, {} negatives ({} hard), train accuracy {:.4f}",
                         c.at("name").get<std::string>(), c.at("cols").get<int>(), c.at("rows").get<int>(),
                         c.at("positives").get<int>(), c.at("negatives").get<int>(), c.at("hard_negatives").get<int>(),
                         c.at("train_accuracy").get<double>());
        ctx.log().info("trained in {:.1f} s", m.training.at("seconds").get<double>());
        write_detector(ctx.output("model"), m);
      })
      .build();
}

NodeType detect_node() {
  return NodeTypeBuilder("ibr.detect.cars", 1)
      .label("Detect cars")
      .category("objects")
      .doc(
          "Finds cars in every view with the detector ibr.detect.train made: each component's HOG filter "
          "or CNN head evaluated densely over an image pyramid, scores calibrated to probabilities, non-maximum "
          "suppression across components; boxes touching the image border are flagged truncated. Same "
          "ports as ibr.detect.dnn.")
      .input("scene", DataType::Scene, "the views to search")
      .input("model", DataType::TrainedModel, "the detector (ibr.detect.train); required by this node", false)
      .output("detections", DataType::Detections, "per view: boxes, calibrated score, component, truncated")
      .params(detect_param_table())
      .run([](NodeContext& ctx) {
        const auto t0 = std::chrono::steady_clock::now();
        const DetectOptions o = detect_param_table().read(ctx.params());
        if (!ctx.has_input("model"))
          throw NodeError("input 'model' is not linked: link the 'model' output of an ibr.detect.train node");
        const DetectorModel m = read_detector(ctx.input("model"));
        const Artifact& sa = ctx.input("scene");
        const data::Scene scene = data::read_scene(sa);
        data::Detections out;
        out.detector = "ibr.detect.cars";
        json seconds = json::array();
        double pixels = 0, total = 0;
        struct Found {
          std::vector<data::Detection> boxes;
          double seconds;
        };
        out.views.resize(scene.cameras.size());
        data::for_each_view_batched<Found>(
            ctx, static_cast<int>(scene.cameras.size()), "searched",
            [&](int i) {
              const cv::Mat img = data::read_scene_image(sa, scene.cameras[static_cast<std::size_t>(i)]);
              const auto t0 = std::chrono::steady_clock::now();
              Found f{detect(img, m, o), 0.0};
              f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
              return f;
            },
            [&](int i, Found f) {
              const data::Camera& c = scene.cameras[static_cast<std::size_t>(i)];
              out.views[static_cast<std::size_t>(i)] = {c.name, c.width, c.height, std::move(f.boxes)};
              seconds.push_back(f.seconds);
              pixels += double(c.width) * c.height;
              total += f.seconds;
            });
        std::size_t boxes = 0;
        for (const auto& v : out.views) boxes += v.boxes.size();
        out.info = {{"components", m.components.size()},
                    {"seconds_per_view", seconds},
                    {"seconds_per_megapixel", pixels > 0 ? total / (pixels / 1e6) : 0.0},
                    {"threshold", o.threshold}};
        ctx.log().info("{} boxes in {} views, {:.3f} s per Mpixel", boxes, out.views.size(),
                       out.info.at("seconds_per_megapixel").get<double>());
        out.info["chain"] =
            data::chain_with(json::object(), ctx.node_id(), "ibr.detect.cars",
                             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        data::write_detections(ctx.output("detections"), out);
      })
      .build();
}

}  // namespace

void register_detect_cars_nodes(Registry& registry) {
  registry.add(train_node());
  registry.add(detect_node());
}

}  // namespace ibrflow
