#include "ibrflow/detect_cars/train.h"

#include "ibrflow/cad_database/hog.h"
#include "ibrflow/scene_synthetic/render.h"
#include "ibrflow/scene_synthetic/street.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace ibrflow::detect_cars {
namespace fs = std::filesystem;
using cad_database::HogMap;
using cad_database::kHogDims;

namespace {

constexpr double kPi = 3.14159265358979323846;

void report(const std::function<void(double, const std::string&)>& p, double f, const std::string& m) {
  if (p) p(f, m);
}

}  // namespace

cv::Mat background_crop(const std::vector<cv::Mat>& bgs, cv::Size size, cv::RNG& rng, double kmin, double kmax) {
  const cv::Mat& b = bgs[static_cast<std::size_t>(rng.uniform(0, static_cast<int>(bgs.size())))];
  const double kfit = std::min(b.cols / double(size.width), b.rows / double(size.height));
  const double k = std::min(kfit, rng.uniform(kmin, kmax));
  const int w = std::max(1, static_cast<int>(size.width * k)), h = std::max(1, static_cast<int>(size.height * k));
  const int x = rng.uniform(0, std::max(1, b.cols - w + 1)), y = rng.uniform(0, std::max(1, b.rows - h + 1));
  cv::Mat out;
  cv::resize(b(cv::Rect(x, y, std::min(w, b.cols - x), std::min(h, b.rows - y))), out, size, 0, 0, cv::INTER_AREA);
  return out;
}

namespace {

std::vector<float> window_of(const cv::Mat& patch, const Component& c, int cell) {
  const HogMap m = cad_database::hog(patch, cell);
  return cad_database::hog_window(m, 1, 1, c.filter_rows(), c.filter_cols());
}

}  // namespace

int component_of(double abs_sin, int components) {
  if (components <= 1) return 0;
  if (components == 2) return abs_sin >= 0.7 ? 0 : 1;
  return abs_sin >= 0.87 ? 0 : abs_sin >= 0.42 ? 1 : 2;
}

std::vector<Component> make_components(const std::vector<Render>& renders, int components, int cells_high, int pad) {
  static const char* kNames3[] = {"side", "diagonal", "front-back"};
  static const char* kNames2[] = {"side", "oblique"};
  const int n = std::clamp(components, 1, 3);
  std::vector<Component> out(static_cast<std::size_t>(n));
  const double edges3[] = {0.87, 1.0001, 0.42, 0.87, 0.0, 0.42}, edges2[] = {0.7, 1.0001, 0.0, 0.7};
  for (int k = 0; k < n; ++k) {
    Component& c = out[static_cast<std::size_t>(k)];
    c.name = n == 1 ? "all" : n == 2 ? kNames2[k] : kNames3[k];
    c.sin_min = n == 1 ? 0.0 : n == 2 ? edges2[2 * k] : edges3[2 * k];
    c.sin_max = n == 1 ? 1.0 : std::min(1.0, n == 2 ? edges2[2 * k + 1] : edges3[2 * k + 1]);
    std::vector<double> aspects;
    for (const auto& r : renders)
      if (component_of(r.abs_sin, n) == k && r.box.height > 0) aspects.push_back(double(r.box.width) / r.box.height);
    if (aspects.empty()) throw std::invalid_argument("no render falls in detector component '" + c.name + "'");
    std::nth_element(aspects.begin(), aspects.begin() + static_cast<std::ptrdiff_t>(aspects.size() / 2), aspects.end());
    c.rows = std::max(2, cells_high);
    c.cols = std::clamp(static_cast<int>(std::lround(aspects[aspects.size() / 2] * c.rows)), 2, 40);
    c.pad = std::max(0, pad);
  }
  return out;
}

std::vector<Render> database_renders(const cad_database::Database& db) {
  std::vector<Render> renders;
  for (std::size_t m = 0; m < db.models.size(); ++m)
    for (std::size_t v = 0; v < db.views.size(); ++v) {
      Render r;
      r.colour = db.colour(static_cast<int>(m), static_cast<int>(v));
      r.mask = db.mask(static_cast<int>(m), static_cast<int>(v));
      r.box = cv::boundingRect(r.mask);
      r.abs_sin = std::abs(std::sin(db.views[v].azimuth_deg * kPi / 180));
      if (!r.box.empty()) renders.push_back(std::move(r));
    }
  if (renders.empty()) throw std::invalid_argument("every render of the model database is empty");
  return renders;
}

std::vector<Render> training_renders(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds) {
  if (backgrounds.empty()) throw std::invalid_argument("no car-free background images to train against");
  if (db.models.empty() || db.views.empty()) throw std::invalid_argument("the model database holds no renders");
  return database_renders(db);
}

namespace {

// A background's HOG maps at scales 1, 2^(-1/4), ... while the image's
// shorter side still spans `min_rows` cells: computed once, mined by every
// component in every round.
struct Pyramid {
  int short_side = 0;  // px, of the image
  std::vector<std::pair<double, HogMap>> levels;
};

Pyramid pyramid(const cv::Mat& img, int cell, int min_rows) {
  Pyramid p;
  p.short_side = std::min(img.cols, img.rows);
  const double step = std::pow(2.0, -1.0 / 4);
  for (double s = 1.0; s * p.short_side >= min_rows * cell; s *= step) {
    cv::Mat level;
    cv::resize(img, level, {}, s, s, cv::INTER_AREA);
    p.levels.emplace_back(s, cad_database::hog(level, cell));
  }
  return p;
}

// Windows of `c` on every level of `p` it fits, whose margin is at least
// `floor`, the best `keep` of them.
std::vector<std::vector<float>> mine(const Pyramid& p, const Component& c, int cell, double floor, int keep) {
  struct Hit {
    float margin;
    std::vector<float> x;
  };
  std::vector<Hit> hits;
  // As far past the border as detection looks: windows half outside the
  // image (zero cells) must be negatives too, or they fire at every edge.
  const int kBorder = DetectOptions{}.border_cells;
  for (const auto& [s, m] : p.levels) {
    if (s * p.short_side < c.filter_rows() * cell) break;
    const cv::Mat resp = filter_response(m, c, kBorder);
    for (int r = 0; r < resp.rows; ++r)
      for (int col = 0; col < resp.cols; ++col) {
        const float v = resp.at<float>(r, col);
        if (v < floor) continue;
        if (local_maximum(resp, r, col))
          hits.push_back(
              {v, cad_database::hog_window(m, r - kBorder, col - kBorder, c.filter_rows(), c.filter_cols())});
      }
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.margin > b.margin; });
  std::vector<std::vector<float>> out;
  for (auto& h : hits) {
    if (static_cast<int>(out.size()) >= keep) break;
    out.push_back(std::move(h.x));
  }
  return out;
}

}  // namespace

std::vector<cv::Mat> street_backgrounds(int n, int width, int height) {
  std::vector<cv::Mat> out;
  for (int i = 0; i < n; ++i) {
    scene_synthetic::StreetSpec spec;
    spec.seed = 1000u + static_cast<std::uint32_t>(i);
    spec.views = scene_synthetic::kMinViews;
    spec.width = width;
    spec.height = height;
    scene_synthetic::SceneModel model = scene_synthetic::build_street(spec);
    std::erase_if(model.parts, [](const scene_synthetic::MeshPart& p) {
      return p.material == scene_synthetic::kCarPaint || p.material == scene_synthetic::kCarWindow ||
             p.material == scene_synthetic::kCarTyre;
    });
    scene_synthetic::Renderer renderer(model);
    const auto path = scene_synthetic::street_path(spec);
    // Two views per street, far apart along its path.
    for (int k : {1, static_cast<int>(path.size()) - 2})
      out.push_back(renderer.render(path[static_cast<std::size_t>(k)].camera).rgb);
  }
  return out;
}

std::vector<cv::Mat> clutter_backgrounds(int n, int width, int height, std::uint32_t seed) {
  std::vector<cv::Mat> out;
  cv::RNG rng(seed * 2654435761u + 17u);
  for (int i = 0; i < n; ++i) {
    cv::Mat img(height, width, CV_8UC3);
    switch (i % 3) {
      case 0: {  // mosaic
        const int block = rng.uniform(4, 48);
        cv::Mat small(std::max(1, height / block), std::max(1, width / block), CV_8UC3);
        rng.fill(small, cv::RNG::UNIFORM, 0, 256);
        cv::resize(small, img, img.size(), 0, 0, cv::INTER_NEAREST);
        break;
      }
      case 1: {  // rectangles and lines over a gradient
        for (int y = 0; y < height; ++y) img.row(y).setTo(cv::Scalar::all(40 + 160.0 * y / height));
        for (int k = 0; k < 60; ++k) {
          const cv::Scalar c(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
          const cv::Point a(rng.uniform(0, width), rng.uniform(0, height)),
              b(rng.uniform(0, width), rng.uniform(0, height));
          if (k % 2)
            cv::rectangle(img, a, b, c, rng.uniform(0, 2) ? cv::FILLED : rng.uniform(1, 6));
          else
            cv::line(img, a, b, c, rng.uniform(1, 8));
        }
        break;
      }
      default: {  // blurred noise
        rng.fill(img, cv::RNG::UNIFORM, 0, 256);
        cv::GaussianBlur(img, img, {0, 0}, rng.uniform(0.5, 4.0));
        break;
      }
    }
    out.push_back(img);
  }
  return out;
}

std::vector<cv::Mat> folder_backgrounds(const fs::path& folder, std::vector<std::string>* skipped) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(folder, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    std::string e = it->path().extension().string();
    for (auto& ch : e) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (e == ".png" || e == ".jpg" || e == ".jpeg") files.push_back(it->path());
  }
  std::sort(files.begin(), files.end());
  std::vector<cv::Mat> out;
  for (const auto& f : files) {
    cv::Mat m = cv::imread(f.string(), cv::IMREAD_COLOR);
    if (m.empty() || m.cols < 32 || m.rows < 32) {
      if (skipped) skipped->push_back(f.string());
      continue;
    }
    out.push_back(m);
  }
  return out;
}

namespace {

// Where a car's box goes in a patch: the component's object cells, scaled
// by 1 +- 6 % and moved by +-5 % (plus `at`'s growth and shift, in box sizes).
struct Target {
  double x, y, w, h;
};
Target jittered_target(const Component& c, int cell, cv::RNG& rng, const Placement& at) {
  const double w = at.grow * c.cols * cell * (1 + rng.uniform(-0.06, 0.06)),
               h = at.grow * c.rows * cell * (1 + rng.uniform(-0.06, 0.06));
  const double x = (c.pad + 1) * cell + 0.5 * (c.cols * cell - w) + (at.shift_x + rng.uniform(-0.05, 0.05)) * w;
  const double y = (c.pad + 1) * cell + 0.5 * (c.rows * cell - h) + (at.shift_y + rng.uniform(-0.05, 0.05)) * h;
  return {x, y, w, h};
}

}  // namespace

cv::Mat positive_patch(const cv::Mat& colour, const cv::Mat& mask, const Component& c, int cell,
                       const std::vector<cv::Mat>& backgrounds, const TrainOptions& o, cv::RNG& rng,
                       const Placement& at) {
  const cv::Size size((c.filter_cols() + 2) * cell, (c.filter_rows() + 2) * cell);
  cv::Mat patch = background_crop(backgrounds, size, rng);
  const cv::Rect box = cv::boundingRect(mask);
  if (box.empty()) return patch;
  // The car fills the component's object cells, jittered in scale and place.
  const auto [tx, ty, tw, th] = jittered_target(c, cell, rng, at);
  const bool flip = rng.uniform(0.0, 1.0) < 0.5;
  const double sx = tw / box.width, sy = th / box.height;
  cv::Matx23d A = flip ? cv::Matx23d(-sx, 0, tx + tw + sx * box.x, 0, sy, ty - sy * box.y)
                       : cv::Matx23d(sx, 0, tx - sx * box.x, 0, sy, ty - sy * box.y);
  cv::Mat car, alpha;
  const int interp = sx < 1 ? cv::INTER_AREA : cv::INTER_LINEAR;
  cv::warpAffine(colour, car, A, size, interp, cv::BORDER_CONSTANT);
  cv::warpAffine(mask, alpha, A, size, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  if (rng.uniform(0.0, 1.0) < o.recolour) {
    cv::Mat hsv;
    cv::cvtColor(car, hsv, cv::COLOR_BGR2HSV);
    const int shift = rng.uniform(0, 180);
    for (int y = 0; y < hsv.rows; ++y)
      for (int x = 0; x < hsv.cols; ++x)
        hsv.at<cv::Vec3b>(y, x)[0] = static_cast<std::uint8_t>((hsv.at<cv::Vec3b>(y, x)[0] + shift) % 180);
    cv::cvtColor(hsv, car, cv::COLOR_HSV2BGR);
  }
  car.convertTo(car, CV_8UC3, rng.uniform(0.7, 1.3), rng.uniform(-20.0, 20.0));
  for (int y = 0; y < size.height; ++y) {
    const auto* a = alpha.ptr<std::uint8_t>(y);
    const auto* s = car.ptr<cv::Vec3b>(y);
    auto* d = patch.ptr<cv::Vec3b>(y);
    for (int x = 0; x < size.width; ++x) {
      const float t = a[x] / 255.0f;
      for (int k = 0; k < 3; ++k) d[x][k] = cv::saturate_cast<std::uint8_t>(t * s[x][k] + (1 - t) * d[x][k]);
    }
  }
  if (rng.uniform(0.0, 1.0) < o.occlusion) {
    // Something in front: from a side or from below, 15-40 % of the car.
    const double f = rng.uniform(0.15, 0.4);
    cv::Rect r;
    const int side = rng.uniform(0, 3);
    if (side == 0)
      r = cv::Rect(int(tx), int(ty + th * (1 - f)), int(tw), int(th * f) + cell);
    else if (side == 1)
      r = cv::Rect(int(tx) - cell, int(ty), int(tw * f) + cell, int(th));
    else
      r = cv::Rect(int(tx + tw * (1 - f)), int(ty), int(tw * f) + cell, int(th));
    r &= cv::Rect(0, 0, size.width, size.height);
    if (!r.empty()) background_crop(backgrounds, r.size(), rng).copyTo(patch(r));
  }
  if (rng.uniform(0.0, 1.0) < o.blur) cv::GaussianBlur(patch, patch, {0, 0}, rng.uniform(0.5, 1.5));
  cv::Mat noise(patch.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 3);
  cv::Mat p16;
  patch.convertTo(p16, CV_16SC3);
  p16 += noise;
  p16.convertTo(patch, CV_8UC3);
  return patch;
}

cv::Mat example_patch(const cv::Mat& image, const data::Box& box, const Component& c, int cell, cv::RNG& rng) {
  const cv::Size size((c.filter_cols() + 2) * cell, (c.filter_rows() + 2) * cell);
  // The box onto the object cells, jittered like the composited positives.
  const auto [tx, ty, tw, th] = jittered_target(c, cell, rng, {});
  const double sx = tw / std::max(box.width(), 1.0), sy = th / std::max(box.height(), 1.0);
  // The image region the patch covers, read through a grey canvas where it
  // leaves the image, then shrunk by area (no aliasing on near cars).
  const cv::Rect region(static_cast<int>(std::floor(box.x0 - tx / sx)), static_cast<int>(std::floor(box.y0 - ty / sy)),
                        std::max(1, static_cast<int>(std::ceil(size.width / sx))),
                        std::max(1, static_cast<int>(std::ceil(size.height / sy))));
  cv::Mat canvas(region.size(), CV_8UC3, cv::Scalar::all(128));
  const cv::Rect inside = region & cv::Rect(0, 0, image.cols, image.rows);
  if (!inside.empty()) image(inside).copyTo(canvas(inside - region.tl()));
  cv::Mat patch;
  cv::resize(canvas, patch, size, 0, 0, sx < 1 && sy < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (rng.uniform(0, 2)) cv::flip(patch, patch, 1);
  return patch;
}

DetectorModel train_detector(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds,
                             const TrainOptions& o, const std::function<void(double, const std::string&)>& progress,
                             const std::vector<SceneExample>& examples) {
  const auto t0 = std::chrono::steady_clock::now();
  constexpr int kCell = 8;
  report(progress, 0.0, "reading the renders");
  const std::vector<Render> renders = training_renders(db, backgrounds);
  DetectorModel model;
  model.cell = kCell;
  model.components = make_components(renders, o.components, o.cells_high, o.pad);
  json record = {{"models", db.models.size()},
                 {"viewpoints", db.views.size()},
                 {"backgrounds", backgrounds.size()},
                 {"example_views", examples.size()},
                 {"seed", o.seed},
                 {"components", json::array()}};
  const int n = static_cast<int>(model.components.size());
  int min_rows = model.components.front().filter_rows();
  for (const auto& c : model.components) min_rows = std::min(min_rows, c.filter_rows());
  std::vector<Pyramid> pyramids(backgrounds.size());
  tbb::parallel_for(std::size_t(0), backgrounds.size(),
                    [&](std::size_t b) { pyramids[b] = pyramid(backgrounds[b], kCell, min_rows); });
  for (int k = 0; k < n; ++k) {
    Component& c = model.components[static_cast<std::size_t>(k)];
    const int d = c.filter_rows() * c.filter_cols() * kHogDims;
    cv::RNG rng(o.seed * 7919u + static_cast<unsigned>(k));
    std::vector<float> x;
    std::vector<int> y;
    const auto add = [&](const std::vector<float>& v, int label) {
      x.insert(x.end(), v.begin(), v.end());
      y.push_back(label);
    };
    std::vector<const Render*> mine_renders;
    for (const auto& r : renders)
      if (component_of(r.abs_sin, n) == k) mine_renders.push_back(&r);
    for (const Render* r : mine_renders)
      for (int s = 0; s < o.samples_per_render; ++s)
        add(window_of(positive_patch(r->colour, r->mask, c, kCell, backgrounds, o, rng), c, kCell), 1);
    for (const auto& e : examples)
      for (const auto& car : e.cars)
        if (car.whole && component_of(car.abs_sin, n) == k)
          for (int s = 0; s < o.example_samples; ++s)
            add(window_of(example_patch(e.image, car.box, c, kCell, rng), c, kCell), 1);
    const int positives = static_cast<int>(y.size());
    const cv::Size psize((c.filter_cols() + 2) * kCell, (c.filter_rows() + 2) * kCell);
    for (int i = 0; i < o.negatives; ++i)
      add(window_of(background_crop(backgrounds, psize, rng, 0.3, 4.0), c, kCell), -1);
    report(progress, (k + 0.2) / n, c.name + ": " + std::to_string(positives) + " positives");
    SvmOptions so;
    so.C = o.C;
    so.seed = o.seed;
    so.positive_weight = 1.0;
    LinearSvm svm = train_svm(x, d, y, so);
    int hard_total = 0;
    for (int round = 0; round < o.mining_rounds; ++round) {
      c.w = svm.w;
      c.bias = svm.bias;
      std::vector<std::vector<std::vector<float>>> found(backgrounds.size());
      tbb::parallel_for(std::size_t(0), backgrounds.size(),
                        [&](std::size_t b) { found[b] = mine(pyramids[b], c, kCell, -1.0, o.hard_per_image); });
      int hard = 0;
      for (const auto& f : found)
        for (const auto& v : f) add(v, -1), ++hard;
      hard_total += hard;
      report(progress, (k + 0.3 + 0.5 * (round + 1) / std::max(1, o.mining_rounds)) / n,
             c.name + ": round " + std::to_string(round + 1) + ", " + std::to_string(hard) + " hard negatives");
      if (hard == 0) break;
      svm = train_svm(x, d, y, so);
    }
    c.w = svm.w;
    c.bias = svm.bias;
    // Training accuracy, then the calibration on fresh positives and the
    // hardest background windows of the final filter.
    int correct = 0;
    for (std::size_t i = 0; i < y.size(); ++i) correct += (svm.score(x.data() + i * d) > 0) == (y[i] > 0);
    std::vector<double> margins;
    std::vector<int> labels;
    cv::RNG cal(o.seed * 104729u + static_cast<unsigned>(k));
    for (const Render* r : mine_renders) {
      const auto v = window_of(positive_patch(r->colour, r->mask, c, kCell, backgrounds, o, cal), c, kCell);
      margins.push_back(svm.score(v.data()));
      labels.push_back(1);
    }
    for (const auto& b : pyramids)
      for (const auto& v : mine(b, c, kCell, -1.5, o.hard_per_image)) {
        margins.push_back(svm.score(v.data()));
        labels.push_back(-1);
      }
    for (int i = 0; i < std::max(200, o.negatives / 5); ++i) {
      const auto v = window_of(background_crop(backgrounds, psize, cal, 0.3, 4.0), c, kCell);
      margins.push_back(svm.score(v.data()));
      labels.push_back(-1);
    }
    c.calibration = calibrate(margins, labels);
    record["components"].push_back({{"name", c.name},
                                    {"rows", c.rows},
                                    {"cols", c.cols},
                                    {"renders", mine_renders.size()},
                                    {"positives", positives},
                                    {"negatives", static_cast<int>(y.size()) - positives},
                                    {"hard_negatives", hard_total},
                                    {"epochs", svm.epochs},
                                    {"train_accuracy", double(correct) / y.size()},
                                    {"calibration", {{"a", c.calibration.a}, {"b", c.calibration.b}}}});
  }
  record["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  model.training = record;
  report(progress, 1.0, "trained");
  return model;
}

}  // namespace ibrflow::detect_cars
