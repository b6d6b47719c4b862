// Car-shaped meshes written as OBJ + MTL, so tests and the shipped demo have
// a CAD database without downloading one: a bevelled body, a cabin with
// glass sides, windscreen and rear window, and four wheels, in the TORCS
// layout (metres, +Y up, length along X, width along Z). Shapes differ in
// length, width, height, cabin placement and roof, like sedans, hatchbacks,
// vans and pickups.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::cad_database {

struct CarShape {
  std::string name = "sedan";
  double length = 4.5, width = 1.8, height = 1.45;
  double sill = 0.3;          // body bottom above the ground
  double belt = 0.55;         // body top (the cabin's base), fraction of height
  double cabin_rear = 0.2;    // cabin base from the rear, fraction of length
  double cabin_front = 0.68;  // cabin base end, fraction of length
  double roof_inset = 0.12;   // the roof is shorter than the cabin base by this fraction of length, each end
  double wheel_radius = 0.32;
  std::array<float, 3> paint{0.6f, 0.1f, 0.08f};  // linear RGB
};

// Six shapes of distinct proportions (sedan, hatchback, van, suv, pickup, coupe).
std::vector<CarShape> procedural_car_shapes();

// Writes DIR/<name>/model.obj and model.mtl; returns the OBJ's path.
std::filesystem::path write_procedural_car(const std::filesystem::path& dir, const CarShape& shape);

}  // namespace ibrflow::cad_database
