#include "ibrflow/depth_learn/nodes.h"

#include "ibrflow/data/features.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/data/truth.h"
#include "ibrflow/depth_errors/errors.h"
#include "ibrflow/depth_errors/evaluate.h"
#include "ibrflow/depth_learn/refiner.h"
#include "ibrflow/node.h"
#include "ibrflow/read_input.h"

#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <fstream>
#include <map>

namespace ibrflow::depth_learn {
namespace {

constexpr const char* kModelKind = "depth_refiner";
constexpr const char* kWeights = "refiner.pt";

data::FeatureSet read_errors(const Artifact& a, const std::string& port) {
  data::FeatureSet f = read_input(port.c_str(), [&] { return data::read_features(a); });
  if (f.kind != "depth_errors" || f.channels != 9)
    throw NodeError("input '" + port + "': features of kind '" + f.kind + "' with " + std::to_string(f.channels) +
                    " channels, not ibr.depth.errors' 'depth_errors' with 9");
  return f;
}

// Each errors view's network input, from the scene image of the same name.
std::vector<cv::Mat> inputs_of(const data::FeatureSet& f, const Artifact& sa, const data::Scene& scene,
                               const std::string& port) {
  std::map<std::string, const data::Camera*> camera_of;
  for (const auto& c : scene.cameras) camera_of[c.name] = &c;
  std::vector<cv::Mat> out;
  for (const auto& v : f.views) {
    const auto c = camera_of.find(v.name);
    if (c == camera_of.end()) throw NodeError("input '" + port + "' has no view '" + v.name + "' of the errors");
    cv::Mat photo = read_input(port.c_str(), [&] { return data::read_scene_image(sa, *c->second); });
    cv::resize(photo, photo, v.map.size(), 0, 0, cv::INTER_AREA);
    out.push_back(network_input(photo, v.map));
  }
  return out;
}

cv::Mat channel(const cv::Mat& m, int k) {
  cv::Mat c;
  cv::extractChannel(m, c, k);
  return c;
}

void learn(NodeContext& ctx) {
  const LearnParams p = learn_param_table().read(ctx.params());
  const auto errors = ctx.inputs("errors"), scenes = ctx.inputs("scene"), truths = ctx.inputs("truth");
  if (errors.size() != scenes.size() || errors.size() != truths.size())
    throw NodeError("inputs 'errors', 'scene' and 'truth' have " + std::to_string(errors.size()) + ", " +
                    std::to_string(scenes.size()) + " and " + std::to_string(truths.size()) +
                    " links: link one of each per street, in the same order");
  std::vector<Example> train, validation;
  for (std::size_t k = 0; k < errors.size(); ++k) {
    ctx.check_cancel();
    const std::string n = std::to_string(k + 1);
    const data::FeatureSet f = read_errors(*errors[k], "errors");
    const data::Scene scene = read_input("scene", [&] { return data::read_scene(*scenes[k]); });
    const data::Truth truth = read_input("truth", [&] {
      return data::read_truth(*truths[k], {true, false, false, false});
    });
    std::map<std::string, const cv::Mat*> truth_of;
    for (const auto& t : truth.views)
      if (!t.depth.empty()) truth_of[t.name] = &t.depth;
    const std::vector<cv::Mat> inputs = inputs_of(f, *scenes[k], scene, "scene");
    int kept = 0;
    for (std::size_t i = 0; i < f.views.size(); ++i) {
      const auto t = truth_of.find(f.views[i].name);
      if (t == truth_of.end()) continue;
      Example e{inputs[i], log_ratio_target(channel(f.views[i].map, 4), *t->second)};
      (p.validation_every > 0 && (kept + 1) % p.validation_every == 0 ? validation : train).push_back(std::move(e));
      ++kept;
    }
    if (kept == 0) throw NodeError("link " + n + ": no view of input 'errors' has true depth in input 'truth'");
  }
  DepthRefiner r(p.channels, static_cast<std::uint64_t>(p.seed));
  TrainOptions o;
  o.steps = p.steps, o.batch = p.batch, o.crop = p.crop, o.learning_rate = p.learning_rate;
  o.seed = static_cast<std::uint64_t>(p.seed);
  const double train_before = r.loss(train), val_before = r.loss(validation);
  TrainRecord rec;
  try {
    rec = r.train(
        train, o, [&](double f) { ctx.progress(f, "training"); }, [&] { ctx.check_cancel(); });
  } catch (const std::invalid_argument& e) {
    throw NodeError(e.what());
  }
  const double train_after = r.loss(train), val_after = r.loss(validation);
  ctx.log().info("{} training and {} validation views; loss {:.5f} -> {:.5f} (validation {:.5f} -> {:.5f}) in {:.0f} s",
                 train.size(), validation.size(), train_before, train_after, val_before, val_after, rec.seconds);
  ArtifactWriter& w = ctx.output("model");
  r.save(w.path(kWeights));
  json training = {{"examples", train.size()},
                   {"validation_examples", validation.size()},
                   {"loss_before", train_before},
                   {"loss_after", train_after},
                   {"validation_loss_before", val_before},
                   {"validation_loss_after", val_after},
                   {"seconds", rec.seconds},
                   {"steps", p.steps},
                   {"loss_curve_every_50", json::array()}};
  for (std::size_t s = 0; s < rec.loss.size(); s += 50) training["loss_curve_every_50"].push_back(rec.loss[s]);
  w.write_json("model.json", {{"ibrflow_model", 1},
                              {"kind", kModelKind},
                              {"channels", p.channels},
                              {"input_channels", kInputChannels},
                              {"weights", kWeights},
                              {"training", training}});
  w.meta()["training"] = training;
}

DepthRefiner read_model(const Artifact& a) {
  const std::string where = "input 'model' (" + a.dir().string() + ")";
  if (!a.has_file("model.json")) throw NodeError(where + ": missing model.json");
  json j;
  try {
    j = json::parse(std::ifstream(a.file("model.json")));
  } catch (const json::exception& e) {
    throw NodeError(where + ": model.json: " + e.what());
  }
  if (j.value("kind", std::string()) != kModelKind)
    throw NodeError(where + ": model.json kind is '" + j.value("kind", std::string()) + "', not '" + kModelKind +
                    "' (ibr.depth.learn)");
  if (j.value("input_channels", 0) != kInputChannels)
    throw NodeError(where + ": the model reads " + std::to_string(j.value("input_channels", 0)) +
                    " input planes, this build " + std::to_string(kInputChannels));
  const json ch = j.value("channels", json());
  if (!ch.is_number_integer()) throw NodeError(where + ": model.json has no integer 'channels'");
  const std::string file = j.value("weights", std::string(kWeights));
  if (!a.has_file(file)) throw NodeError(where + ": missing " + file);
  try {
    return DepthRefiner::load(a.file(file), ch.get<int>());
  } catch (const std::exception& e) {
    throw NodeError(where + ": " + e.what());
  }
}

void refine(NodeContext& ctx) {
  const RefineParams p = refine_param_table().read(ctx.params());
  const Artifact& sa = ctx.input("scene");
  const data::Scene scene = read_input("scene", [&] { return data::read_scene(sa); });
  const data::FeatureSet f = read_errors(ctx.input("errors"), "errors");
  const DepthRefiner r = read_model(ctx.input("model"));
  const std::vector<cv::Mat> inputs = inputs_of(f, sa, scene, "scene");
  data::FeatureSet out;
  out.kind = "refined_depth";
  out.channels = 3;
  out.options = {{"channels", {"depth", "depth_before", "log_ratio"}},
                 {"only_flagged", p.only_flagged},
                 {"min_change", p.min_change}};
  double seconds = 0;
  long changed = 0, pixels = 0;
  for (std::size_t i = 0; i < f.views.size(); ++i) {
    ctx.check_cancel();
    ctx.progress(static_cast<double>(i) / f.views.size(), "refining " + f.views[i].name);
    const auto t0 = std::chrono::steady_clock::now();
    cv::Mat delta = r.predict(inputs[i]);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const cv::Mat before = channel(f.views[i].map, 4), labels = channel(f.views[i].map, 0);
    delta.setTo(0, cv::abs(delta) < p.min_change);
    if (p.only_flagged)
      delta.setTo(0, (labels != depth_errors::kMissingOccluder) & (labels != depth_errors::kExtraOccluder));
    const cv::Mat after = apply_log_ratio(before, delta);
    for (int y = 0; y < before.rows; ++y)
      for (int x = 0; x < before.cols; ++x)
        if (before.at<float>(y, x) > 0) ++pixels, changed += std::abs(delta.at<float>(y, x)) > 0.05f;
    data::FeatureView v;
    v.name = f.views[i].name;
    v.camera = f.views[i].camera;
    cv::merge(std::vector<cv::Mat>{after, before, delta}, v.map);
    out.views.push_back(std::move(v));
  }
  ArtifactWriter& w = ctx.output("refined");
  data::write_features(w, out);
  const double per_view = out.views.empty() ? 0.0 : seconds / static_cast<double>(out.views.size());
  w.meta()["seconds_per_view"] = per_view;
  w.meta()["changed_over_5pct"] = pixels ? static_cast<double>(changed) / static_cast<double>(pixels) : 0.0;
  ctx.log().info("refined {} views, {:.3f} s per view; {:.1f} % of the depth pixels moved by more than 5 %",
                 out.views.size(), per_view, pixels ? 100.0 * changed / pixels : 0.0);
}

}  // namespace

const ParamTable<LearnParams>& learn_param_table() {
  using P = LearnParams;
  static const auto t =
      ParamTable<P>()
          .number("channels", &P::channels, 2, 256, "", "feature maps at full scale (twice as many at the coarse one)")
          .number("steps", &P::steps, 1, 1000000, "", "Adam steps (more: slower, lower loss)")
          .number("batch", &P::batch, 1, 1024, "crops", "crops per step")
          .number("crop", &P::crop, 8, 4096, "px", "side of the square training crops of the label maps")
          .number("learning_rate", &P::learning_rate, 1e-6, 1.0, "", "Adam's step, cosine-decayed to 5 %")
          .number("seed", &P::seed, 0, 2147483647, "", "initial weights and crops")
          .number("validation_every", &P::validation_every, 0, 1000, "views",
                  "every k-th view of each street is kept out of training and scored (0: none)");
  return t;
}

const ParamTable<RefineParams>& refine_param_table() {
  static const auto t =
      ParamTable<RefineParams>()
          .flag("only_flagged", &RefineParams::only_flagged,
                "apply the predicted correction only on pixels ibr.depth.errors labels missing or extra occluder")
          .number("min_change", &RefineParams::min_change, 0.0, 1.0, "log ratio",
                  "predicted changes smaller than this are not applied (the network's small corrections are noise "
                  "on depth that is right)");
  return t;
}

void register_depth_learn_nodes(Registry& registry) {
  registry.add(
      NodeTypeBuilder("ibr.depth.learn", 1)
          .label("Learn depth correction")
          .category("depth")
          .doc("Trains the learned depth correction of thesis 5.3 on synthetic truth: a two-scale CNN (Eigen et "
               "al. 2014, CPU-sized, libtorch) reads each view's colours, the depth ibr.depth.errors checked and "
               "its photo-consistency cues (rho(d), the best depths of the search in front and behind, the "
               "labels) and predicts log(true depth / depth) per pixel, smooth-L1 over random crops. Link one "
               "errors, scene and truth per street (ibr.scene.synthetic or ibr.scene.assets, seeds not scored "
               "later), in the same order.")
          .multi_input("errors", DataType::Features, "the labels and checked depth of each street (ibr.depth.errors)")
          .multi_input("scene", DataType::Scene, "each street's views (for their colours)")
          .multi_input("truth", DataType::DepthMaps, "each street's true depth")
          .output("model", DataType::TrainedModel,
                  "model.json (kind depth_refiner, channels, training record with train and validation loss) + "
                  "refiner.pt")
          .params(learn_param_table())
          .run(learn)
          .build());
  registry.add(NodeTypeBuilder("ibr.depth.refine", 1)
                   .label("Refine depth (learned)")
                   .category("depth")
                   .doc("Applies a model of ibr.depth.learn to each view of ibr.depth.errors' output: the "
                        "checked depth times exp(predicted log ratio). Output: features of kind "
                        "refined_depth (refined depth, depth before, log ratio) at the labels' size; "
                        "ibr.eval.depth_errors scores it against truth (input 'refined').")
                   .input("scene", DataType::Scene, "the views (their colours)")
                   .input("errors", DataType::Features, "the labels and checked depth (ibr.depth.errors)")
                   .input("model", DataType::TrainedModel, "the model (ibr.depth.learn)")
                   .output("refined", DataType::Features, "refined depth, depth before, log ratio")
                   .params(refine_param_table())
                   .run(refine)
                   .build());
}

}  // namespace ibrflow::depth_learn
