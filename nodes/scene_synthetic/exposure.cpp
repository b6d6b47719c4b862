#include "ibrflow/scene_synthetic/generate.h"
#include "ibrflow/scene_synthetic/rng.h"

#include <cmath>

namespace ibrflow::scene_synthetic {

const ParamTable<ExposureJitter>& exposure_param_table() {
  static const auto t =
      ParamTable<ExposureJitter>()
          .number("exposure_jitter", &ExposureJitter::gain, 0.0, 1.0, "log gain",
                  "per training view, a gain exp(U(-x, x)) on its image (held-out views keep true colours)")
          .number("white_balance_jitter", &ExposureJitter::white_balance, 0.0, 1.0, "log gain",
                  "per training view and channel, a further gain exp(U(-x, x))");
  return t;
}

void jitter_exposure(Generated& g, const ExposureJitter& j) {
  if (!(j.gain > 0) && !(j.white_balance > 0)) return;
  Rng rng(j.seed, 900u);
  json per_view = json::array();
  for (std::size_t k = 0; k < g.train_views.size(); ++k) {
    const double gain = std::exp(rng.uniform(-j.gain, j.gain));
    double f[3];  // R, G, B
    for (double& c : f) c = gain * std::exp(rng.uniform(-j.white_balance, j.white_balance));
    cv::Mat& rgb = g.renders[static_cast<std::size_t>(g.train_views[k])].rgb;
    // BGR order in the image.
    rgb.convertTo(rgb, CV_32FC3);
    rgb = rgb.mul(cv::Scalar(f[2], f[1], f[0]));
    rgb.convertTo(rgb, CV_8UC3);  // rounds and saturates at 0 and 255
    per_view.push_back({{"name", g.train.cameras[k].name}, {"gain", gain}, {"rgb", {f[0], f[1], f[2]}}});
  }
  g.train.extra["synthetic"]["exposure"] = {
      {"gain", j.gain}, {"white_balance", j.white_balance}, {"seed", j.seed}, {"views", per_view}};
}

}  // namespace ibrflow::scene_synthetic
