// Object substitution at render time (thesis §4.5): the pieces of the mixed
// renderer that need no GL. Each posed car becomes a world-frame mesh (the
// morphed hull, the aligned stock model, or the stock model at its initial
// pose); in every source view the superpixels it covers are labelled none,
// so the selective background never smears the badly reconstructed car
// across the frame; the car drawn by ULR on its mesh is composited over.
#pragma once

#include "ibrflow/data/labels.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/data/scene.h"

#include <opencv2/core.hpp>

#include <functional>
#include <string>
#include <vector>

namespace ibrflow::render_mixed {

// Which mesh stands in for a car.
enum class CarMesh {
  Morphed,  // ibr.mesh.morph's hull (extra.morph.mesh); the aligned stock model where it has none
  Aligned,  // the database model at the pose
  Initial,  // the database model at the pose before alignment (extra.align.initial_model_to_world)
};

struct PosedCar {
  int object = 0;
  std::string name;
  data::TriMesh mesh;     // world frame
  bool fallback = false;  // Morphed asked, the object had no morphed mesh: the aligned model
};

// The world-frame meshes of the posed objects. `database_mesh(model)` gives
// a database model's mesh (model frame; nullptr: none), `morphed(object)`
// the morphed one (world frame; nullptr: none). Objects that are not posed
// or whose model has no mesh are left out; a bad pose matrix throws
// std::invalid_argument naming the object.
std::vector<PosedCar> posed_cars(const data::ObjectPoses& poses, CarMesh which,
                                 const std::function<const data::TriMesh*(int model)>& database_mesh,
                                 const std::function<const data::TriMesh*(int object)>& morphed);

// One mesh of all cars (ULR draws a single proxy).
data::TriMesh merged(const std::vector<PosedCar>& cars);

// 255 where any car covers a pixel of the camera, grown by `margin_px`
// (a square structuring element).
cv::Mat car_mask(const std::vector<PosedCar>& cars, const data::Camera& c, int margin_px);

// Labels none every superpixel (CV_32S ids) with at least `cover` of its
// pixels under the mask; returns how many it dropped. Ids outside `labels`
// are ignored (their superpixels are not drawn anyway).
int drop_covered(std::vector<data::SuperpixelLabel>& labels, const cv::Mat& superpixels, const cv::Mat& mask,
                 double cover);

// The car pass over the background: where `car_coverage` is set, the car's
// colour, and the coverage of either.
void composite(cv::Mat& image, cv::Mat& coverage, const cv::Mat& car_image, const cv::Mat& car_coverage);

}  // namespace ibrflow::render_mixed
