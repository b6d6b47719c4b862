#include "ibrflow/eval/color_fit.h"

#include <cmath>
#include <stdexcept>

namespace ibrflow::eval {

bool ColorFit::identity() const {
  for (const auto& c : channels)
    if (c.fitted) return false;
  return true;
}

namespace {

// Channel names for messages: OpenCV images are BGR.
std::string channel_name(int c, int channels) {
  if (channels == 3 || channels == 4) {
    static const char* bgra[] = {"b", "g", "r", "a"};
    return bgra[c];
  }
  return std::to_string(c);
}

struct Moments {
  double n = 0, mx = 0, my = 0, sxx = 0, sxy = 0;
};

// f(channel, render value, photo value) for every channel of every masked pixel.
template <class F>
void for_masked(const cv::Mat& x, const cv::Mat& y, const cv::Mat& mask, F&& f) {
  const int ch = x.channels();
  for (int r = 0; r < x.rows; ++r) {
    const uchar *px = x.ptr<uchar>(r), *py = y.ptr<uchar>(r), *pm = mask.ptr<uchar>(r);
    for (int c = 0; c < x.cols; ++c)
      if (pm[c])
        for (int k = 0; k < ch; ++k) f(static_cast<std::size_t>(k), px[c * ch + k], py[c * ch + k]);
  }
}

// Two passes (means, then centred sums), so large offsets lose no precision.
std::vector<Moments> channel_moments(const cv::Mat& x, const cv::Mat& y, const cv::Mat& mask) {
  std::vector<Moments> m(static_cast<std::size_t>(x.channels()));
  for_masked(x, y, mask, [&](std::size_t k, double xv, double yv) {
    m[k].n += 1;
    m[k].mx += xv;
    m[k].my += yv;
  });
  for (auto& s : m)
    if (s.n > 0) s.mx /= s.n, s.my /= s.n;
  for_masked(x, y, mask, [&](std::size_t k, double xv, double yv) {
    const double dx = xv - m[k].mx, dy = yv - m[k].my;
    m[k].sxx += dx * dx;
    m[k].sxy += dx * dy;
  });
  return m;
}

}  // namespace

ColorFit fit_color(const cv::Mat& render, const cv::Mat& photo, const cv::Mat& mask, std::size_t min_pixels) {
  if (render.empty() || photo.empty()) throw std::invalid_argument("colour fit: empty image");
  if (render.size() != photo.size() || render.type() != photo.type() || render.depth() != CV_8U)
    throw std::invalid_argument("colour fit: render and photo must be 8-bit images of one size and channel count");
  if (mask.type() != CV_8U || mask.size() != render.size())
    throw std::invalid_argument("colour fit: mask must be an 8-bit single-channel image of the render's size");
  const int ch = render.channels();
  ColorFit f;
  f.channels.assign(static_cast<std::size_t>(ch), ChannelFit{});
  f.pixels = static_cast<std::size_t>(cv::countNonZero(mask));
  if (f.pixels < std::max<std::size_t>(min_pixels, 1)) {
    f.status = "too few pixels (" + std::to_string(f.pixels) + " < " +
               std::to_string(std::max<std::size_t>(min_pixels, 1)) + "): identity";
    return f;
  }
  const std::vector<Moments> m = channel_moments(render, photo, mask);
  std::string notes;
  for (int k = 0; k < ch; ++k) {
    const Moments& s = m[static_cast<std::size_t>(k)];
    ChannelFit& c = f.channels[static_cast<std::size_t>(k)];
    // Variance below (1/16 grey level)^2 per pixel: the render channel is
    // constant over the mask and the gain undetermined.
    if (!(s.sxx > s.n / 256.0)) {
      notes +=
          (notes.empty() ? "" : "; ") + std::string("constant render channel ") + channel_name(k, ch) + ": identity";
      continue;
    }
    const double gain = s.sxy / s.sxx;  // sxx > 0 above
    const double offset = s.my - gain * s.mx;
    if (!std::isfinite(gain) || !std::isfinite(offset)) {
      notes +=
          (notes.empty() ? "" : "; ") + std::string("non-finite fit of channel ") + channel_name(k, ch) + ": identity";
      continue;
    }
    c = {gain, offset, true};
  }
  if (!notes.empty()) f.status = notes;
  return f;
}

cv::Mat apply_color_fit(const cv::Mat& render, const ColorFit& fit) {
  if (render.depth() != CV_8U || static_cast<int>(fit.channels.size()) != render.channels())
    throw std::invalid_argument("colour fit: the fit has " + std::to_string(fit.channels.size()) +
                                " channels but the image " + std::to_string(render.channels()));
  const int ch = render.channels();
  cv::Mat out(render.size(), render.type());
  for (int r = 0; r < render.rows; ++r) {
    const uchar* p = render.ptr<uchar>(r);
    uchar* q = out.ptr<uchar>(r);
    for (int i = 0; i < render.cols * ch; ++i) {
      const ChannelFit& c = fit.channels[static_cast<std::size_t>(i % ch)];
      q[i] = cv::saturate_cast<uchar>(c.gain * p[i] + c.offset);
    }
  }
  return out;
}

}  // namespace ibrflow::eval
