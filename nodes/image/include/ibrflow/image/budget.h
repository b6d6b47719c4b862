// The memory guard shared by the nodes that create images.
#pragma once

#include "ibrflow/node.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>

namespace ibrflow::image {

// More than this many pixels over all images of a set is refused: at 3 bytes
// a pixel, 256 MPixel is already ~770 MB that every downstream node reads.
inline constexpr std::uint64_t kMaxTotalPixels = 256'000'000;

// Throws NodeError when `count` images of `size` exceed kMaxTotalPixels;
// `context` (may be empty) says what was asked, `advice` how to fix it.
inline void check_pixel_budget(int count, cv::Size size, const std::string& context, const std::string& advice) {
  const std::uint64_t total = static_cast<std::uint64_t>(count) * static_cast<std::uint64_t>(size.width) *
                              static_cast<std::uint64_t>(size.height);
  if (total <= kMaxTotalPixels) return;
  throw NodeError((context.empty() ? "" : context + ": ") + std::to_string(count) + " images of " +
                  std::to_string(size.width) + "x" + std::to_string(size.height) + " are " +
                  std::to_string(total / 1'000'000) + " MPixel in all, more than the limit of " +
                  std::to_string(kMaxTotalPixels / 1'000'000) + " MPixel; " + advice);
}

}  // namespace ibrflow::image
