// A procedural "street" seen from a camera that slides sideways: a test scene
// that needs no input files. Facades with window grids stand on a textured
// ground, distant buildings and sky behind them, lamp posts in front, so
// consecutive views overlap and show parallax like a photo sequence.
//
// Output is bit-for-bit a function of the spec: the random choices use
// std::mt19937 (its sequence is fixed by the standard) with distributions
// written here (libstdc++'s std::uniform_*_distribution may change), and the
// shading uses only + - * / and floor, which IEEE arithmetic makes exact.
#pragma once

#include "ibrflow/image/budget.h"

#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <vector>

namespace ibrflow::image {

struct PatternSpec {
  int count = 8;
  int width = 320;
  int height = 240;
  std::uint32_t seed = 1;
  // Fraction of a view's facade width seen again in the next view.
  double overlap = 0.75;
};

// Throws ibrflow::NodeError naming the param when the spec is out of range or
// over the pixel budget (check_pixel_budget).
void check_pattern_spec(const PatternSpec& s);

// Deterministic distributions over a std::mt19937.
double uniform01(std::mt19937& g);                      // [0, 1), 32 random bits
double uniform(std::mt19937& g, double lo, double hi);  // [lo, hi)
int uniform_int(std::mt19937& g, int lo, int hi);       // [lo, hi], hi >= lo

class StreetScene {
 public:
  explicit StreetScene(const PatternSpec& s);  // calls check_pattern_spec
  const PatternSpec& spec() const { return spec_; }
  // View i in [0, count): CV_8UC3, BGR, sRGB-encoded.
  cv::Mat render(int view) const;
  // Camera position along the street (world units; facades at depth 1).
  double camera_x(int view) const;

  struct Building {
    double x0, x1, height;
    double r, g, b;            // base colour
    double floor_h, column_w;  // window grid pitch
    double win_w, win_h;       // window size as a fraction of the pitch
    std::uint32_t id;          // seeds the per-window variation
  };

 private:
  friend struct SceneShader;
  PatternSpec spec_;
  double step_ = 0;
  std::vector<Building> facades_;
  std::vector<Building> skyline_;
  std::vector<double> posts_;  // x of each lamp post
};

// All views of the scene.
std::vector<cv::Mat> render_pattern(const PatternSpec& s);

}  // namespace ibrflow::image
