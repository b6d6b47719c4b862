// Training the car detector from the CAD database (ibr.detect.train): the
// renders composited over car-free backgrounds with scale, position, colour,
// blur and occlusion jitter (and mirrored) are the positives of each
// viewpoint component; random background windows the first negatives, then
// rounds of hard-negative mining on the backgrounds (Dalal & Triggs 2005;
// Felzenszwalb et al. 2010); finally each component's margins are
// calibrated on fresh positives and mined negatives.
#pragma once

#include "ibrflow/cad_database/database.h"
#include "ibrflow/detect_cars/detector.h"

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace ibrflow::detect_cars {

enum class Classifier { kHogSvm, kCnn };

struct TrainOptions {
  Classifier classifier = Classifier::kHogSvm;
  int components = 3;  // 1 (all views), 2 (side / rest) or 3 (side / diagonal / front-back)
  int cells_high = 6;  // HOG filter rows the car fills
  int pad = 1;         // context cells
  int samples_per_render = 2;
  int example_samples = 16;  // jittered positives per whole car of the 'examples' views (they are few)
  int negatives = 6000;      // random background windows per component
  int mining_rounds = 3;
  int hard_per_image = 150;  // hard negatives taken per background image, per round and component
  double C = 0.01;
  double occlusion = 0.3;       // probability that an occluder covers part of a positive
  double blur = 0.3;            // probability of a blurred positive
  double recolour = 0.5;        // probability of a random paint hue
  int street_backgrounds = 16;  // procedural car-free street renders
  int clutter_backgrounds = 8;  // procedural clutter: mosaics, rectangles, lines, noise
  int background_width = 640, background_height = 480;
  std::string backgrounds;  // optional folder of car-free images (PNG/JPEG), added to the streets
  std::uint32_t seed = 1;
  // The CNN (classifier kCnn): its window height in 8-px cells, width of its
  // layers, training epochs before and after each mining round, step size,
  // and the share of positives cut by a simulated image border. Each stage
  // (before and after each mining round) decays the step size along a cosine
  // to `cnn_lr_floor` of it; the weights that mine and ship are an
  // exponential average over steps (`cnn_average`, 0 = the last step's).
  int cnn_cells_high = 4;
  int cnn_channels = 32;
  int cnn_epochs = 8;
  int cnn_mining_epochs = 3;
  double cnn_learning_rate = 2e-3;
  double cnn_lr_floor = 0.05;
  double cnn_average = 0.99;
  double truncation = 0.25;
};

// A database render: colour, mask, the mask's box and how side-on it is.
struct Render {
  cv::Mat colour, mask;
  cv::Rect box;
  double abs_sin = 0;
};
// Every non-empty render of every model. Throws std::invalid_argument when
// all are empty.
std::vector<Render> database_renders(const cad_database::Database& db);
// The renders a detector trains on, after the checks both trainers need:
// std::invalid_argument when there are no backgrounds or no renders.
std::vector<Render> training_renders(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds);
// The component of a viewpoint: how side-on the camera sees the car.
int component_of(double abs_sin, int components);
// One component per viewpoint cluster, `cells_high` rows, as wide as the
// median aspect of its renders. Throws std::invalid_argument for an empty
// cluster.
std::vector<Component> make_components(const std::vector<Render>& renders, int components, int cells_high, int pad);
// A random crop of a random background, `kmin`-`kmax` times `size`, resized to `size`.
cv::Mat background_crop(const std::vector<cv::Mat>& bgs, cv::Size size, cv::RNG& rng, double kmin = 0.4,
                        double kmax = 2.5);

// Car-free backgrounds: the procedural street of ibr.scene.synthetic with its
// car removed, seen from `n` cameras of streets of seeds 1000 + i (never the
// benchmark's seeds). Needs OpenGL.
std::vector<cv::Mat> street_backgrounds(int n, int width, int height);
// Clutter no car looks like: colour mosaics of random block sizes,
// rectangles and lines over gradients, blurred noise; deterministic from
// the seed. Negatives from these keep the filters off strong texture the
// streets lack.
std::vector<cv::Mat> clutter_backgrounds(int n, int width, int height, std::uint32_t seed);
// Every readable image under `folder` (sorted); `skipped` gets the others.
std::vector<cv::Mat> folder_backgrounds(const std::filesystem::path& folder, std::vector<std::string>* skipped);

// A rendered view with its cars' true boxes (ibr.scene.assets truth): cars
// in their context (the scene's light, shading, occluders, neighbours) as
// positives, and for the CNN the windows around them as hard negatives.
struct ExampleCar {
  data::Box box;       // visible box, px
  double abs_sin = 1;  // how side-on the camera sees it
  bool whole = true;   // neither cut by the border nor too small: a positive
};
struct SceneExample {
  cv::Mat image;
  std::vector<ExampleCar> cars;
};
// The patch of component `c` (one cell of margin, as positive_patch) with
// `box` of `image` filling its object cells, jittered and maybe mirrored;
// outside the image: border grey.
cv::Mat example_patch(const cv::Mat& image, const data::Box& box, const Component& c, int cell, cv::RNG& rng);

// `progress(fraction, message)` may throw to cancel. Throws
// std::invalid_argument when there are no backgrounds or no renders.
// `examples`' whole cars are positives too.
DetectorModel train_detector(const cad_database::Database& db, const std::vector<cv::Mat>& backgrounds,
                             const TrainOptions& o,
                             const std::function<void(double, const std::string&)>& progress = {},
                             const std::vector<SceneExample>& examples = {});

// A positive training patch: a render (colour + mask) composited over a
// background crop for component `c`, jittered as TrainOptions say; the patch
// has one extra cell of margin all round, so the window starts at cell (1, 1).
// `at` moves the car off the window: grown past it, or shifted by a share
// of its own size, the window sees a part of a car, a negative.
struct Placement {
  double grow = 1.0, shift_x = 0.0, shift_y = 0.0;
};
cv::Mat positive_patch(const cv::Mat& colour, const cv::Mat& mask, const Component& c, int cell,
                       const std::vector<cv::Mat>& backgrounds, const TrainOptions& o, cv::RNG& rng,
                       const Placement& at = {});

}  // namespace ibrflow::detect_cars
