// Synthetic scenes with known cameras and exact observations, and the files
// the importers read, written beside them.
#pragma once

#include "ibrflow/data/scene.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <string>

namespace ibrflow::test {

namespace fs = std::filesystem;

struct SynthOptions {
  int views = 6;
  int points = 150;
  int width = 160, height = 120;
  double focal = 150;
  double radius = 5;                                 // cameras on an arc of this radius around the points
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // added to every world coordinate
  double pair_baseline = 0;                          // > 0: view 1 sits this far from view 0
  unsigned seed = 7;
};

// Cameras looking at a cloud in [-1,1]^3 (+ offset), world +Y down like the
// cameras; every point seen by >= 2 views, observations exact.
data::Scene make_scene(const SynthOptions& o = {});

// One PNG per camera, named by camera.name, of the camera's size: noise, so
// resampling errors show.
void write_images(const data::Scene& s, const fs::path& dir);

// A file's bytes ("" when it cannot be read), and a file written whole:
// the tests that corrupt model files edit them as text.
std::string read_text(const fs::path& p);
void write_text(const fs::path& p, const std::string& s);

// Max over every observation of |projection - stored pixel|.
double max_reprojection_error(const data::Scene& s);

// Camera-by-camera and point-by-point equality (exact), as gtest failures.
void expect_same_scene(const data::Scene& a, const data::Scene& b);

// Runs the callable expecting data::DataError and returns its message.
std::string data_error(const std::function<void()>& fn);

}  // namespace ibrflow::test
