#include "ibrflow/detect_cars/cnn.h"

#include "cnn_net.h"

#include <opencv2/imgproc.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <thread>

namespace ibrflow::detect_cars {

namespace {

void report(const std::function<void(double, const std::string&)>& p, double f, const std::string& m) {
  if (p) p(f, m);
}

// BGR uint8 images of one size -> [n, 3, h, w] floats, grey 128 at 0.
torch::Tensor to_tensor(const std::vector<const cv::Mat*>& imgs) {
  const int h = imgs.front()->rows, w = imgs.front()->cols;
  torch::Tensor t = torch::empty({static_cast<long>(imgs.size()), h, w, 3}, torch::kUInt8);
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    const cv::Mat m = imgs[i]->isContinuous() ? *imgs[i] : imgs[i]->clone();
    std::memcpy(t[static_cast<long>(i)].data_ptr(), m.data, static_cast<std::size_t>(h) * w * 3);
  }
  return t.permute({0, 3, 1, 2}).to(torch::kFloat).sub_(128.0).div_(64.0);
}

cv::Mat pad_grey(const cv::Mat& img, int px) {
  cv::Mat out;
  cv::copyMakeBorder(img, out, px, px, px, px, cv::BORDER_CONSTANT, cv::Scalar::all(kBorderGrey));
  return out;
}

// A positive as a car cut by the image border: everything past a vertical
// (or, rarely, horizontal) line through the car is border grey.
void cut_by_border(cv::Mat& patch, const Component& c, int cell, cv::RNG& rng) {
  const int x0 = (c.pad + 1) * cell, y0 = (c.pad + 1) * cell, w = c.cols * cell, h = c.rows * cell;
  const double keep = rng.uniform(0.45, 0.85);
  const int side = rng.uniform(0, 5);  // 0-1 left, 2-3 right, 4 bottom
  cv::Rect r;
  if (side < 2)
    r = cv::Rect(0, 0, x0 + static_cast<int>(w * (1 - keep)), patch.rows);
  else if (side < 4) {
    const int x = x0 + static_cast<int>(w * keep);
    r = cv::Rect(x, 0, patch.cols - x, patch.rows);
  } else {
    const int y = y0 + static_cast<int>(h * std::max(keep, 0.7));
    r = cv::Rect(0, y, patch.cols, patch.rows - y);
  }
  r &= cv::Rect(0, 0, patch.cols, patch.rows);
  if (!r.empty()) patch(r).setTo(cv::Scalar::all(kBorderGrey));
}

struct Pool {
  std::vector<cv::Mat> negatives;
  int hard = 0;  // of them mined
};

cv::Mat make_positive(const Render& r, const Component& c, int cell, const std::vector<cv::Mat>& bgs,
                      const TrainOptions& o, cv::RNG& rng) {
  cv::Mat p = positive_patch(r.colour, r.mask, c, cell, bgs, o, rng);
  if (rng.uniform(0.0, 1.0) < o.truncation) cut_by_border(p, c, cell, rng);
  return p;
}

// A window on part of a car or beside it (IoU with the car under 0.4): the
// negatives that keep a component from firing on a car's front, back or
// cabin, which background windows never show.
cv::Mat part_of_car(const Render& r, const Component& c, int cell, const std::vector<cv::Mat>& bgs,
                    const TrainOptions& o, cv::RNG& rng) {
  Placement at;
  if (rng.uniform(0, 2)) {
    at.grow = rng.uniform(1.7, 3.0);  // the window inside a larger car
    const double room = 0.5 * (1 - 1 / at.grow);
    at.shift_x = rng.uniform(-room, room);
    at.shift_y = rng.uniform(-room, room);
  } else {
    at.grow = rng.uniform(0.85, 1.15);  // the car beside the window
    at.shift_x = (rng.uniform(0, 2) ? 1 : -1) * rng.uniform(0.6, 0.9);
    at.shift_y = rng.uniform(-0.2, 0.2);
  }
  return positive_patch(r.colour, r.mask, c, cell, bgs, o, rng, at);
}

// Background windows whose margin is at least `floor` (local maxima), best
// first, at most `keep` per image, each as a patch with one cell of margin.
// Windows overlapping a car of `cars[image]` by IoU 0.3 or more are no
// negatives.
void mine(CnnNet& net, const std::vector<cv::Mat>& bgs, const std::vector<Component>& comps, int cell, double floor,
          int keep, std::vector<std::vector<cv::Mat>>& out, const std::vector<std::vector<data::Box>>& cars = {}) {
  const int border = DetectOptions{}.border_cells;
  int min_rows = comps.front().filter_rows();
  for (const auto& c : comps) min_rows = std::min(min_rows, c.filter_rows());
  for (std::size_t bi = 0; bi < bgs.size(); ++bi) {
    const cv::Mat& bg = bgs[bi];
    const std::vector<data::Box> none;
    const auto& avoid = bi < cars.size() ? cars[bi] : none;
    struct Hit {
      float margin;
      cv::Mat patch;
    };
    std::vector<std::vector<Hit>> hits(comps.size());
    const double step = std::pow(2.0, -1.0 / 4);
    for (double s = 1.0; s * std::min(bg.cols, bg.rows) >= min_rows * cell; s *= step) {
      cv::Mat level;
      cv::resize(bg, level, {}, s, s, cv::INTER_AREA);
      const std::vector<cv::Mat> resp = cnn_responses(net, level, border);
      const cv::Mat padded = pad_grey(level, (border + 1) * cell);
      for (std::size_t k = 0; k < comps.size(); ++k) {
        const Component& c = comps[k];
        const cv::Mat& m = resp[k];
        const cv::Size psize((c.filter_cols() + 2) * cell, (c.filter_rows() + 2) * cell);
        for (int r = 0; r < m.rows; ++r)
          for (int col = 0; col < m.cols; ++col) {
            const float v = m.at<float>(r, col);
            if (v < floor) continue;
            if (!local_maximum(m, r, col)) continue;
            if (!avoid.empty()) {
              const double x0 = (col - border + c.pad) * cell / s, y0 = (r - border + c.pad) * cell / s;
              const data::Box object{x0, y0, x0 + c.cols * cell / s, y0 + c.rows * cell / s};
              if (std::any_of(avoid.begin(), avoid.end(),
                              [&](const data::Box& car) { return data::iou(object, car) >= 0.3; }))
                continue;
            }
            const cv::Rect win(col * cell, r * cell, psize.width, psize.height);
            if ((win & cv::Rect(0, 0, padded.cols, padded.rows)) != win) continue;
            hits[k].push_back({v, padded(win).clone()});
          }
      }
    }
    for (std::size_t k = 0; k < comps.size(); ++k) {
      auto& h = hits[k];
      std::sort(h.begin(), h.end(), [](const Hit& a, const Hit& b) { return a.margin > b.margin; });
      for (int i = 0; i < std::min<int>(keep, static_cast<int>(h.size())); ++i)
        out[k].push_back(std::move(h[static_cast<std::size_t>(i)].patch));
    }
  }
}

// Centre logit of each patch for head k, in batches.
std::vector<double> margins(CnnNet& net, std::size_t k, const std::vector<cv::Mat>& patches) {
  torch::NoGradGuard ng;
  std::vector<double> out;
  for (std::size_t i = 0; i < patches.size(); i += 128) {
    std::vector<const cv::Mat*> b;
    for (std::size_t j = i; j < std::min(patches.size(), i + 128); ++j) b.push_back(&patches[j]);
    const torch::Tensor y = net.heads[k]->forward(net.features(to_tensor(b)));
    const auto acc = y.index({torch::indexing::Slice(), 0, 1, 1}).contiguous();
    const float* v = acc.data_ptr<float>();
    out.insert(out.end(), v, v + acc.size(0));
  }
  return out;
}

}  // namespace

double cosine_step(double lr, double floor, double t) {
  t = std::clamp(t, 0.0, 1.0);
  return lr * (floor + (1 - floor) * 0.5 * (1 + std::cos(M_PI * t)));
}

struct WeightAverage::Impl {
  std::vector<torch::Tensor> weights, average;
  double decay = 0;
  long updates = 0;
};

WeightAverage::WeightAverage(CnnNet& net, double decay) : impl_(std::make_unique<Impl>()) {
  torch::NoGradGuard ng;
  impl_->decay = decay;
  for (auto& p : net.parameters()) {
    impl_->weights.push_back(p);
    impl_->average.push_back(p.detach().clone());
  }
}

WeightAverage::~WeightAverage() = default;

double WeightAverage::decay_at(double decay, long n) { return std::min(decay, (1.0 + n) / (10.0 + n)); }

void WeightAverage::update() {
  torch::NoGradGuard ng;
  const double d = decay_at(impl_->decay, impl_->updates++);
  for (std::size_t i = 0; i < impl_->weights.size(); ++i)
    impl_->average[i].mul_(d).add_(impl_->weights[i].detach(), 1 - d);
}

void WeightAverage::swap() {
  torch::NoGradGuard ng;
  for (std::size_t i = 0; i < impl_->weights.size(); ++i) {
    torch::Tensor w = impl_->weights[i].detach().clone();
    impl_->weights[i].detach().copy_(impl_->average[i]);
    impl_->average[i].copy_(w);
  }
}

std::shared_ptr<CnnNet> make_cnn(int channels, const std::vector<Component>& components, std::uint64_t seed) {
  torch::manual_seed(seed);
  auto net = std::make_shared<CnnNet>(channels, components);
  net->eval();
  return net;
}

std::vector<cv::Mat> cnn_responses(const CnnNet& cnet, const cv::Mat& level_bgr, int border) {
  auto& net = const_cast<CnnNet&>(cnet);  // forward is not const in libtorch; no state changes
  torch::NoGradGuard ng;
  const cv::Mat padded = pad_grey(level_bgr, border * 8);
  const torch::Tensor f = net.features(to_tensor({&padded}));
  std::vector<cv::Mat> out;
  for (auto& head : net.heads) {
    const int fr = static_cast<int>((*head->options.kernel_size())[0]);
    const int fc = static_cast<int>((*head->options.kernel_size())[1]);
    if (f.size(2) < fr || f.size(3) < fc) {
      out.emplace_back();
      continue;
    }
    const torch::Tensor y = head->forward(f).index({0, 0}).contiguous();
    cv::Mat m(static_cast<int>(y.size(0)), static_cast<int>(y.size(1)), CV_32F);
    std::memcpy(m.data, y.data_ptr<float>(), sizeof(float) * m.total());
    out.push_back(m);
  }
  return out;
}

DetectorModel train_cnn_detector(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds,
                                 const TrainOptions& o, const std::function<void(double, const std::string&)>& progress,
                                 const std::vector<SceneExample>& examples) {
  const auto t0 = std::chrono::steady_clock::now();
  constexpr int kCell = 8;
  report(progress, 0.0, "reading the renders");
  const std::vector<Render> renders = training_renders(db, backgrounds);
  torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  DetectorModel model;
  model.kind = "cnn";
  model.cell = kCell;
  model.components = make_components(renders, o.components, o.cnn_cells_high, o.pad);
  const std::size_t n = model.components.size();
  auto net = make_cnn(o.cnn_channels, model.components, o.seed);
  std::vector<std::vector<const Render*>> of(n);
  for (const auto& r : renders)
    of[static_cast<std::size_t>(component_of(r.abs_sin, static_cast<int>(n)))].push_back(&r);
  cv::RNG rng(o.seed * 7919u + 3u);
  std::vector<Pool> pools(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Component& c = model.components[k];
    const cv::Size psize((c.filter_cols() + 2) * kCell, (c.filter_rows() + 2) * kCell);
    for (int i = 0; i < o.negatives; ++i)
      pools[k].negatives.push_back(background_crop(backgrounds, psize, rng, 0.3, 4.0));
  }
  std::vector<cv::Mat> example_images;
  std::vector<std::vector<data::Box>> example_cars;
  int example_positives = 0;
  std::vector<int> example_of(n, 0);
  for (const auto& e : examples) {
    example_images.push_back(e.image);
    example_cars.emplace_back();
    for (const auto& c : e.cars) {
      example_cars.back().push_back(c.box);
      example_positives += c.whole;
      if (c.whole) ++example_of[static_cast<std::size_t>(component_of(c.abs_sin, static_cast<int>(n)))];
    }
  }
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(o.cnn_learning_rate));
  WeightAverage average(*net, o.cnn_average);
  // Mining and calibration see the averaged network; training goes on from
  // the weights the optimiser left.
  auto averaged = [&](bool on) {
    if (o.cnn_average > 0) average.swap();
    on ? net->eval() : net->train();
  };
  const int half = 32;
  double last_loss = 0;
  const int rounds = std::max(0, o.mining_rounds);
  const int total_epochs = o.cnn_epochs + rounds * o.cnn_mining_epochs;
  int epoch_done = 0;
  // An epoch: every component's positives, made afresh from its renders, each
  // batch half positives and half negatives drawn from the pool.
  auto train_epochs = [&](int epochs, const std::string& stage) {
    for (int e = 0; e < epochs; ++e) {
      std::vector<std::vector<cv::Mat>> pos(n), parts(n);
      for (std::size_t k = 0; k < n; ++k)
        for (const Render* r : of[k])
          for (int s = 0; s < o.samples_per_render; ++s) {
            pos[k].push_back(make_positive(*r, model.components[k], kCell, backgrounds, o, rng));
            // Any render: a part of a side view can look like a front view.
            const Render& any = renders[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(renders.size())))];
            parts[k].push_back(part_of_car(any, model.components[k], kCell, backgrounds, o, rng));
          }
      for (const auto& ex : examples)
        for (const auto& car : ex.cars)
          if (car.whole) {
            const auto k = static_cast<std::size_t>(component_of(car.abs_sin, static_cast<int>(n)));
            for (int s = 0; s < o.example_samples; ++s)
              pos[k].push_back(example_patch(ex.image, car.box, model.components[k], kCell, rng));
          }
      // Batches of the components interleaved, so the trunk serves all.
      std::vector<std::pair<std::size_t, std::size_t>> order;
      for (std::size_t k = 0; k < n; ++k)
        for (std::size_t i = 0; i < pos[k].size(); i += half) order.emplace_back(k, i);
      for (std::size_t i = order.size(); i > 1; --i)
        std::swap(order[i - 1], order[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(i)))]);
      double sum = 0;
      for (std::size_t b = 0; b < order.size(); ++b) {
        const double lr = cosine_step(o.cnn_learning_rate, o.cnn_lr_floor, (e + double(b) / order.size()) / epochs);
        for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
        const auto [k, i0] = order[b];
        std::vector<const cv::Mat*> batch;
        std::vector<cv::Mat> flipped;
        flipped.reserve(2 * half);
        for (std::size_t i = i0; i < std::min(pos[k].size(), i0 + half); ++i) batch.push_back(&pos[k][i]);
        const long np = static_cast<long>(batch.size());
        // Negatives: as many from the pool, half as many parts of cars.
        for (std::size_t i = i0; i < std::min(parts[k].size(), i0 + half / 2); ++i) batch.push_back(&parts[k][i]);
        const long nparts = static_cast<long>(batch.size()) - np;
        const auto& neg = pools[k].negatives;
        for (long j = 0; j < np; ++j) {
          const cv::Mat& m = neg[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(neg.size())))];
          if (rng.uniform(0, 2)) {
            flipped.emplace_back();
            cv::flip(m, flipped.back(), 1);
            batch.push_back(&flipped.back());
          } else {
            batch.push_back(&m);
          }
        }
        torch::Tensor y = torch::cat({torch::ones({np}), torch::zeros({np + nparts})});
        opt.zero_grad();
        const torch::Tensor logit =
            net->heads[k]->forward(net->features(to_tensor(batch))).index({torch::indexing::Slice(), 0, 1, 1});
        torch::Tensor loss = torch::binary_cross_entropy_with_logits(logit, y);
        loss.backward();
        opt.step();
        average.update();
        sum += loss.item<double>();
        if (progress && b % 16 == 0)
          progress(0.9 * (epoch_done + double(b) / order.size()) / std::max(1, total_epochs), stage);
      }
      last_loss = order.empty() ? 0.0 : sum / order.size();
      ++epoch_done;
      report(progress, 0.9 * epoch_done / std::max(1, total_epochs),
             stage + ": epoch " + std::to_string(e + 1) + ", loss " + std::to_string(last_loss));
    }
  };
  net->train();
  train_epochs(o.cnn_epochs, "training");
  for (int round = 0; round < rounds; ++round) {
    averaged(true);
    std::vector<std::vector<cv::Mat>> hard(n);
    mine(*net, backgrounds, model.components, kCell, -1.0, o.hard_per_image, hard);
    mine(*net, example_images, model.components, kCell, -1.0, o.hard_per_image, hard, example_cars);
    int found = 0;
    for (std::size_t k = 0; k < n; ++k) {
      found += static_cast<int>(hard[k].size());
      pools[k].hard += static_cast<int>(hard[k].size());
      for (auto& h : hard[k]) pools[k].negatives.push_back(std::move(h));
    }
    report(progress, 0.9 * epoch_done / std::max(1, total_epochs),
           "round " + std::to_string(round + 1) + ": " + std::to_string(found) + " hard negatives");
    averaged(false);
    if (found == 0) break;
    train_epochs(o.cnn_mining_epochs, "round " + std::to_string(round + 1));
  }
  averaged(true);
  report(progress, 0.92, "calibrating");
  // Calibration on fresh positives, the hardest windows of the final network
  // and random background windows, as for the HOG filters.
  std::vector<std::vector<cv::Mat>> hard(n);
  mine(*net, backgrounds, model.components, kCell, -1.5, o.hard_per_image, hard);
  mine(*net, example_images, model.components, kCell, -1.5, o.hard_per_image, hard, example_cars);
  cv::RNG cal(o.seed * 104729u + 5u);
  json record = {{"classifier", "cnn"},
                 {"models", db.models.size()},
                 {"viewpoints", db.views.size()},
                 {"backgrounds", backgrounds.size()},
                 {"example_views", examples.size()},
                 {"example_cars", example_positives},
                 {"seed", o.seed},
                 {"channels", o.cnn_channels},
                 {"epochs", total_epochs},
                 {"learning_rate", o.cnn_learning_rate},
                 {"lr_floor", o.cnn_lr_floor},
                 {"average", o.cnn_average},
                 {"final_loss", last_loss},
                 {"components", json::array()}};
  for (std::size_t k = 0; k < n; ++k) {
    Component& c = model.components[k];
    std::vector<cv::Mat> pos, neg = std::move(hard[k]);
    for (const Render* r : of[k]) {
      pos.push_back(make_positive(*r, c, kCell, backgrounds, o, cal));
      neg.push_back(part_of_car(*r, c, kCell, backgrounds, o, cal));
    }
    const cv::Size psize((c.filter_cols() + 2) * kCell, (c.filter_rows() + 2) * kCell);
    for (int i = 0; i < std::max(200, o.negatives / 5); ++i)
      neg.push_back(background_crop(backgrounds, psize, cal, 0.3, 4.0));
    const std::vector<double> mp = margins(*net, k, pos), mn = margins(*net, k, neg);
    std::vector<double> all = mp;
    all.insert(all.end(), mn.begin(), mn.end());
    std::vector<int> labels(mp.size(), 1);
    labels.insert(labels.end(), mn.size(), -1);
    c.calibration = calibrate(all, labels);
    int correct = 0;
    for (double m : mp) correct += m > 0;
    for (double m : mn) correct += m <= 0;
    record["components"].push_back(
        {{"name", c.name},
         {"rows", c.rows},
         {"cols", c.cols},
         {"renders", of[k].size()},
         {"positives", static_cast<int>(of[k].size()) * o.samples_per_render + example_of[k] * o.example_samples},
         {"negatives", pools[k].negatives.size()},
         {"hard_negatives", pools[k].hard},
         {"train_accuracy", all.empty() ? 0.0 : double(correct) / all.size()},
         {"calibration", {{"a", c.calibration.a}, {"b", c.calibration.b}}}});
  }
  record["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  model.training = record;
  model.cnn = net;
  report(progress, 1.0, "trained");
  return model;
}

void write_cnn(ArtifactWriter& out, const DetectorModel& m, json& model_json) {
  if (!m.cnn) throw std::invalid_argument("write_cnn: the model has no network");
  auto net = m.cnn;
  torch::serialize::OutputArchive ar;
  net->save(ar);
  ar.save_to(out.path("cnn.pt").string());
  model_json["cnn"] = {{"channels", net->channels}, {"weights", "cnn.pt"}};
}

std::shared_ptr<CnnNet> read_cnn(const Artifact& a, const json& model_json, const std::vector<Component>& components) {
  const std::string where = "detector model '" + a.dir().string() + "'";
  const json& j = model_json.at("cnn");
  const int ch = j.at("channels").get<int>();
  if (ch < 2 || ch > 1024) throw data::DataError(where + ": cnn.channels " + std::to_string(ch) + " is out of range");
  const std::string file = j.at("weights").get<std::string>();
  if (!a.has_file(file)) throw data::DataError(where + ": missing " + file);
  auto net = std::make_shared<CnnNet>(ch, components);
  std::vector<std::vector<long>> shapes;
  for (const auto& p : net->parameters()) shapes.push_back(p.sizes().vec());
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(a.file(file).string());
    net->load(ar);
    // load() takes tensors of any shape: a network of another width would
    // only fail, or worse run, later.
    const auto params = net->parameters();
    if (params.size() != shapes.size())
      throw data::DataError(where + ": " + file + " holds another number of tensors than model.json's network");
    for (std::size_t i = 0; i < params.size(); ++i)
      if (params[i].sizes().vec() != shapes[i])
        throw data::DataError(where + ": " + file + " tensor " + std::to_string(i) + " has another shape than the " +
                              std::to_string(ch) + "-channel network of model.json");
  } catch (const c10::Error& e) {
    const std::string what = e.what_without_backtrace();
    throw data::DataError(where + ": " + file + " is not the network model.json describes: " +
                          what.substr(0, std::min<std::size_t>(what.size(), 300)));
  }
  net->eval();
  return net;
}

}  // namespace ibrflow::detect_cars
