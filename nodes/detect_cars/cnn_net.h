// The network of cnn.h, for cnn.cpp and its tests only: the public headers
// keep CnnNet opaque so users of the detector need no libtorch headers.
#pragma once

#include "ibrflow/detect_cars/detector.h"

#include <torch/torch.h>

#include <string>
#include <vector>

namespace ibrflow::detect_cars {

namespace nn = torch::nn;

struct CnnNet : nn::Module {
  int channels = 32;
  nn::Sequential trunk{nullptr};
  std::vector<nn::Conv2d> heads;

  CnnNet(int ch, const std::vector<Component>& comps) : channels(ch) {
    const int a = std::max(2, ch / 2), b = ch, c = 2 * ch;
    auto conv = [](int in, int out) { return nn::Conv2d(nn::Conv2dOptions(in, out, 3).padding(1)); };
    trunk = register_module(
        "trunk", nn::Sequential(conv(3, a), nn::ReLU(), nn::MaxPool2d(2), conv(a, b), nn::ReLU(), nn::MaxPool2d(2),
                                conv(b, c), nn::ReLU(), nn::MaxPool2d(2), conv(c, c), nn::ReLU()));
    for (std::size_t k = 0; k < comps.size(); ++k)
      heads.push_back(
          register_module("head" + std::to_string(k),
                          nn::Conv2d(nn::Conv2dOptions(c, 1, {comps[k].filter_rows(), comps[k].filter_cols()}))));
  }
  torch::Tensor features(const torch::Tensor& x) { return trunk->forward(x); }
};

}  // namespace ibrflow::detect_cars
