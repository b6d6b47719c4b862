#include "ibrflow/depth_learn/refiner.h"

#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>
#include <thread>

namespace ibrflow::depth_learn {
namespace {

namespace nn = torch::nn;
namespace F = torch::nn::functional;

nn::Conv2d conv(int in, int out, int dilation = 1) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(dilation).dilation(dilation));
}

// Two scales as Eigen et al.: a coarse branch at a quarter of the size
// (with a dilated layer, so it sees about 40 px of the map around a pixel)
// gives context; the fine branch keeps the edges. Their features are
// joined at full size.
struct NetImpl : nn::Module {
  nn::Sequential coarse{nullptr}, fine{nullptr}, head{nullptr};
  nn::Conv2d out{nullptr};
  explicit NetImpl(int c) {
    coarse = register_module(
        "coarse", nn::Sequential(conv(kInputChannels, c), nn::ReLU(), nn::MaxPool2d(2), conv(c, 2 * c), nn::ReLU(),
                                 nn::MaxPool2d(2), conv(2 * c, 2 * c), nn::ReLU(), conv(2 * c, 2 * c, 2), nn::ReLU()));
    fine = register_module("fine", nn::Sequential(conv(kInputChannels, c), nn::ReLU()));
    head = register_module("head", nn::Sequential(conv(3 * c, c), nn::ReLU()));
    out = register_module("out", conv(c, 1));
    // Zero output: before training the refiner is the identity.
    torch::NoGradGuard g;
    out->weight.zero_();
    out->bias.zero_();
  }
  torch::Tensor forward(const torch::Tensor& x) {
    const auto size = std::vector<long>{x.size(2), x.size(3)};
    auto c = F::interpolate(coarse->forward(x),
                            F::InterpolateFuncOptions().size(size).mode(torch::kBilinear).align_corners(false));
    auto y = out->forward(head->forward(torch::cat({fine->forward(x), c}, 1)));
    return 1.5 * torch::tanh(y / 1.5);
  }
};
TORCH_MODULE(Net);

torch::Tensor to_tensor(const cv::Mat& m) {  // HxWxC float -> 1xCxHxW
  cv::Mat c = m.isContinuous() ? m : m.clone();
  return torch::from_blob(c.data, {1, c.rows, c.cols, c.channels()}, torch::kFloat32).permute({0, 3, 1, 2}).clone();
}

// Smooth L1 over the scored (finite) target pixels; 0 when none.
torch::Tensor masked_loss(const torch::Tensor& pred, const torch::Tensor& target) {
  const auto mask = torch::isfinite(target);
  const auto n = mask.sum();
  if (n.item<long>() == 0) return torch::zeros({}, pred.options());
  const auto t = torch::where(mask, target, torch::zeros_like(target));
  const auto l = F::smooth_l1_loss(pred, t, F::SmoothL1LossFuncOptions().reduction(torch::kNone).beta(0.05));
  return (l * mask).sum() / n;
}

void set_threads() { torch::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))); }

}  // namespace

struct DepthRefiner::Impl {
  int channels;
  Net net;
  Impl(int c) : channels(c), net(c) {}
};

DepthRefiner::DepthRefiner(int channels, std::uint64_t seed) {
  if (channels < 2 || channels > 256)
    throw std::invalid_argument("depth refiner: channels " + std::to_string(channels) + " is not in [2, 256]");
  torch::manual_seed(seed);
  impl_ = std::make_unique<Impl>(channels);
}
DepthRefiner::DepthRefiner(DepthRefiner&&) noexcept = default;
DepthRefiner& DepthRefiner::operator=(DepthRefiner&&) noexcept = default;
DepthRefiner::~DepthRefiner() = default;

int DepthRefiner::channels() const { return impl_->channels; }

TrainRecord DepthRefiner::train(const std::vector<Example>& examples, const TrainOptions& o,
                                const std::function<void(double)>& progress,
                                const std::function<void()>& check_cancel) {
  if (o.steps < 1 || o.batch < 1 || o.crop < 4 || !(o.learning_rate > 0))
    throw std::invalid_argument("depth refiner: steps, batch >= 1, crop >= 4 and learning_rate > 0 are required");
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < examples.size(); ++i) {
    const Example& e = examples[i];
    if (e.input.type() != CV_32FC(kInputChannels) || e.target.type() != CV_32F || e.target.size() != e.input.size())
      throw std::invalid_argument("depth refiner: example " + std::to_string(i) +
                                  " is not a network input with a target of its size");
    if (e.input.cols < o.crop || e.input.rows < o.crop) continue;
    if (cv::countNonZero(e.target == e.target) > 0) usable.push_back(i);  // NaN != NaN
  }
  if (usable.empty())
    throw std::invalid_argument("depth refiner: no example of at least " + std::to_string(o.crop) + "x" +
                                std::to_string(o.crop) + " px has a pixel with both depth and true depth");
  set_threads();
  const auto t0 = std::chrono::steady_clock::now();
  std::mt19937_64 rng(o.seed);
  torch::manual_seed(o.seed);
  std::vector<torch::Tensor> inputs, targets;
  for (std::size_t i : usable) {
    inputs.push_back(to_tensor(examples[i].input));
    targets.push_back(to_tensor(examples[i].target));
  }
  Net& net = impl_->net;
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(o.learning_rate));
  TrainRecord rec;
  for (int step = 0; step < o.steps; ++step) {
    if (check_cancel) check_cancel();
    const double lr = o.learning_rate * (0.05 + 0.95 * 0.5 * (1 + std::cos(M_PI * step / o.steps)));
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    std::vector<torch::Tensor> xs, ts;
    for (int b = 0; b < o.batch; ++b) {
      const std::size_t k = std::uniform_int_distribution<std::size_t>(0, inputs.size() - 1)(rng);
      const long H = inputs[k].size(2), W = inputs[k].size(3);
      const long y = std::uniform_int_distribution<long>(0, H - o.crop)(rng);
      const long x = std::uniform_int_distribution<long>(0, W - o.crop)(rng);
      auto xi = inputs[k].narrow(2, y, o.crop).narrow(3, x, o.crop);
      auto ti = targets[k].narrow(2, y, o.crop).narrow(3, x, o.crop);
      if (rng() & 1) xi = xi.flip({3}), ti = ti.flip({3});  // streets look alike mirrored
      xs.push_back(xi), ts.push_back(ti);
    }
    opt.zero_grad();
    const auto loss = masked_loss(net->forward(torch::cat(xs)), torch::cat(ts));
    loss.backward();
    opt.step();
    rec.loss.push_back(loss.item<double>());
    if (progress && (step % 20 == 0 || step + 1 == o.steps)) progress(static_cast<double>(step + 1) / o.steps);
  }
  net->eval();
  rec.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return rec;
}

double DepthRefiner::loss(const std::vector<Example>& examples) const {
  set_threads();
  torch::NoGradGuard g;
  impl_->net->eval();
  double sum = 0;
  long n = 0;
  for (const Example& e : examples) {
    const auto t = to_tensor(e.target);
    const long k = torch::isfinite(t).sum().item<long>();
    if (k == 0) continue;
    sum += masked_loss(impl_->net->forward(to_tensor(e.input)), t).item<double>() * static_cast<double>(k);
    n += k;
  }
  return n ? sum / static_cast<double>(n) : 0.0;
}

cv::Mat DepthRefiner::predict(const cv::Mat& input) const {
  if (input.type() != CV_32FC(kInputChannels) || input.empty())
    throw std::invalid_argument("depth refiner: the input is not " + std::to_string(kInputChannels) + " float planes");
  set_threads();
  torch::NoGradGuard g;
  impl_->net->eval();
  const auto y = impl_->net->forward(to_tensor(input)).contiguous();
  cv::Mat out(input.rows, input.cols, CV_32F);
  std::copy_n(y.data_ptr<float>(), static_cast<std::size_t>(input.rows) * input.cols, out.ptr<float>());
  return out;
}

void DepthRefiner::save(const std::filesystem::path& file) const {
  torch::serialize::OutputArchive ar;
  impl_->net->save(ar);
  const std::filesystem::path tmp = file.string() + ".partial";
  ar.save_to(tmp.string());
  std::filesystem::rename(tmp, file);
}

DepthRefiner DepthRefiner::load(const std::filesystem::path& file, int channels) {
  const std::string where = "depth refiner '" + file.string() + "'";
  if (!std::filesystem::is_regular_file(file)) throw data::DataError(where + ": no such file");
  DepthRefiner r(channels, 0);
  std::vector<std::vector<long>> shapes;
  for (const auto& p : r.impl_->net->parameters()) shapes.push_back(p.sizes().vec());
  try {
    torch::serialize::InputArchive ar;
    ar.load_from(file.string());
    r.impl_->net->load(ar);
  } catch (const c10::Error& e) {
    const std::string what = e.what_without_backtrace();
    throw data::DataError(where + ": not a depth refiner of " + std::to_string(channels) +
                          " channels: " + what.substr(0, std::min<std::size_t>(what.size(), 300)));
  }
  // load() accepts tensors of any shape: check them against the network.
  const auto params = r.impl_->net->parameters();
  for (std::size_t i = 0; i < params.size(); ++i)
    if (params[i].sizes().vec() != shapes[i])
      throw data::DataError(where + ": tensor " + std::to_string(i) + " is not of the " + std::to_string(channels) +
                            "-channel network");
  r.impl_->net->eval();
  return r;
}

}  // namespace ibrflow::depth_learn
