// Bad input is refused with a message naming the file and the line or record.
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow_test/temp_dir.h"
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using ::testing::HasSubstr;

namespace {

std::string read(const fs::path& p) { return test::read_text(p); }
void write(const fs::path& p, const std::string& s) { test::write_text(p, s); }

// Replaces line `n` (1-based) of a text file.
void set_line(const fs::path& p, std::size_t n, const std::string& text) {
  std::stringstream in(read(p));
  std::string line, out;
  for (std::size_t i = 1; std::getline(in, line); ++i) out += (i == n ? text : line) + "\n";
  write(p, out);
}
std::string get_line(const fs::path& p, std::size_t n) {
  std::stringstream in(read(p));
  std::string line;
  for (std::size_t i = 1; std::getline(in, line); ++i)
    if (i == n) return line;
  return {};
}

class Errors : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = test::make_scene({.views = 3, .points = 20});
    test::write_images(scene, tmp / "images");
    export_colmap_text(scene, tmp / "text");
    export_colmap_binary(scene, tmp / "bin");
  }
  std::string error(const std::string& model) {
    ImportOptions o;
    o.load_images = false;
    return test::data_error([&] { import_scene(tmp / model, o); });
  }
  test::TempDir tmp;
  data::Scene scene;
};

// Text layout written by write_colmap_text: 3 (cameras) / 4 (images, points) comment lines first.
constexpr std::size_t kFirstCamera = 4, kFirstImage = 5, kFirstPoint = 4;

}  // namespace

TEST_F(Errors, MissingImage) {
  fs::remove(tmp / "images" / "view_1.png");
  const std::string e = error("text");
  EXPECT_THAT(e, HasSubstr("images.txt line " + std::to_string(kFirstImage + 2)));
  EXPECT_THAT(e, HasSubstr("view_1.png' not found"));
  EXPECT_THAT(error("bin"), HasSubstr("images.bin record 2"));
}

TEST_F(Errors, ImageSizeNotMatchingItsCamera) {
  cv::imwrite((tmp / "images" / "view_2.png").string(), cv::Mat(10, 12, CV_8UC3, cv::Scalar::all(0)));
  const std::string e = error("text");
  EXPECT_THAT(e, HasSubstr("images.txt line " + std::to_string(kFirstImage + 4)));
  EXPECT_THAT(e,
              HasSubstr("is 12x10, its camera (" + (tmp / "text" / "cameras.txt").string() + " line 6) says 160x120"));
  // Also when the images are read.
  EXPECT_THAT(test::data_error([&] { import_scene(tmp / "text"); }), HasSubstr("is 12x10"));
}

TEST_F(Errors, PointReferencingUnknownImage) {
  const fs::path f = tmp / "text" / "points3D.txt";
  set_line(f, kFirstPoint + 1, "2 0 0 0 1 2 3 0.5 1 0 99 0");
  const std::string e = error("text");
  EXPECT_THAT(e, HasSubstr("points3D.txt line 5: point 2 track refers to unknown image 99"));
}

TEST_F(Errors, PointReferencingUnknownPoint2D) {
  set_line(tmp / "text" / "points3D.txt", kFirstPoint, "1 0 0 0 1 2 3 0.5 1 100000");
  EXPECT_THAT(error("text"), HasSubstr("points3D.txt line 4: point 1 track refers to POINT2D_IDX 100000 of image 1"));
}

TEST_F(Errors, NonFiniteValues) {
  const fs::path f = tmp / "text" / "images.txt";
  std::string l = get_line(f, kFirstImage);
  set_line(f, kFirstImage, "1 nan" + l.substr(l.find(' ', 2)));
  EXPECT_THAT(error("text"), HasSubstr("images.txt line 5: quaternion component is not finite: 'nan'"));
  set_line(tmp / "text" / "cameras.txt", kFirstCamera, "1 PINHOLE 160 120 inf 150 80 60");
  EXPECT_THAT(error("text"), HasSubstr("cameras.txt line 4: camera parameter is not finite: 'inf'"));
  // Binary: a NaN coordinate in the first point (8-byte count, 8-byte id, then x).
  std::string b = read(tmp / "bin" / "points3D.bin");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(b.data() + 16, &nan, 8);
  write(tmp / "bin" / "points3D.bin", b);
  EXPECT_THAT(error("bin"), HasSubstr("points3D.bin record 1 (point 1): coordinate is not finite"));
}

TEST_F(Errors, TruncatedBinaryFiles) {
  for (const char* name : {"cameras.bin", "images.bin", "points3D.bin"}) {
    const std::string whole = read(tmp / "bin" / name);
    write(tmp / "bin" / name, whole.substr(0, whole.size() - 5));
    const std::string e = error("bin");
    EXPECT_THAT(e, HasSubstr(name));
    EXPECT_THAT(e, HasSubstr("truncated"));
    EXPECT_THAT(e, HasSubstr("record"));
    write(tmp / "bin" / name, whole);
  }
  // A count that cannot fit is refused before anything is allocated.
  std::string b = read(tmp / "bin" / "images.bin");
  const std::uint64_t huge = 1ull << 60;
  std::memcpy(b.data(), &huge, 8);
  write(tmp / "bin" / "images.bin", b);
  EXPECT_THAT(error("bin"), HasSubstr("truncated"));
}

TEST_F(Errors, MalformedLines) {
  set_line(tmp / "text" / "points3D.txt", kFirstPoint + 2, "3 0 zero 0 1 2 3 0.5");
  EXPECT_THAT(error("text"), HasSubstr("points3D.txt line 6: point coordinate is not a number: 'zero'"));
  export_colmap_text(scene, tmp / "text");
  set_line(tmp / "text" / "points3D.txt", kFirstPoint, "1 0 0 0 1 2 3 0.5 1");
  EXPECT_THAT(error("text"), HasSubstr("points3D.txt line 4: TRACK entry 0 lacks its POINT2D_IDX"));
  export_colmap_text(scene, tmp / "text");
  set_line(tmp / "text" / "cameras.txt", kFirstCamera, "1 PINHOLE 160 120 150 150 80");
  EXPECT_THAT(error("text"), HasSubstr("cameras.txt line 4: PINHOLE takes 4 params, the line has 3"));
  set_line(tmp / "text" / "cameras.txt", kFirstCamera, "1 FANCY 160 120 150 150 80");
  EXPECT_THAT(error("text"), HasSubstr("cameras.txt line 4: unknown camera model 'FANCY'"));
}

TEST_F(Errors, UnknownCameraId) {
  const fs::path f = tmp / "text" / "images.txt";
  std::string l = get_line(f, kFirstImage);
  // IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME: replace the 9th field.
  std::stringstream ss(l);
  std::string w, out;
  for (int i = 0; ss >> w; ++i) out += (i ? " " : "") + (i == 8 ? std::string("42") : w);
  set_line(f, kFirstImage, out);
  EXPECT_THAT(error("text"), HasSubstr("images.txt line 5: image 1 ('view_0.png') refers to unknown camera 42"));
}

TEST_F(Errors, BundlerAndNerf) {
  const fs::path b = tmp / "bundler";
  test::write_images(scene, b);
  export_bundler(scene, b);
  std::string text = read(b / "bundle.out");
  write(b / "bundle.out", text.substr(0, text.size() / 2));
  EXPECT_THAT(error("bundler"), HasSubstr("bundle.out line"));
  write(b / "bundle.out", "# Bundle file v0.3\n1 1\n100 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 0\n0 0 -5\n1 2 3\n1 7 0 1 1\n");
  EXPECT_THAT(error("bundler"), HasSubstr("bundle.out line 10: point 0 refers to unknown camera 7"));

  const fs::path n = tmp / "nerf";
  fs::create_directories(n);
  write(n / "transforms.json", R"({"fl_x": 100, "w": 160, "h": 120, "frames": [{"file_path": "a.png"}]})");
  EXPECT_THAT(error("nerf"), HasSubstr("transforms.json frame 0: no 'transform_matrix'"));
  write(n / "transforms.json", R"({"frames": [)");
  EXPECT_THAT(error("nerf"), HasSubstr("transforms.json: malformed JSON"));
  write(n / "transforms.json", R"({"fl_x": 100, "w": 160, "h": 120, "frames": [{"file_path": "a.png",
      "transform_matrix": [[2,0,0,0],[0,2,0,0],[0,0,2,0],[0,0,0,1]]}]})");
  EXPECT_THAT(error("nerf"), HasSubstr("frame 0 transform_matrix: rotation is not orthonormal"));
}

TEST_F(Errors, NothingToRead) {
  fs::create_directories(tmp / "empty");
  EXPECT_THAT(error("empty"), HasSubstr("no supported scene in"));
  EXPECT_THAT(error("nowhere"), HasSubstr("no such file or folder"));
}
