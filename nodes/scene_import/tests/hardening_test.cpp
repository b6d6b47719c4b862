// Hardening of the scene readers against bad files: out-of-range numbers,
// names that are FIFOs, devices or folders, truncated images, a missing
// images folder, corrupt PLY counts. Each is refused with a DataError that
// names the file and what is wrong, promptly (no blocking, no endless read).
#include "ibrflow/data/image_set.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/scene_import/bundler.h"
#include "ibrflow/scene_import/colmap.h"
#include "ibrflow/scene_import/export.h"
#include "ibrflow/scene_import/import.h"
#include "ibrflow_test/temp_dir.h"
#include "ply.h"  // nodes/data/src
#include "synth.h"

#include <opencv2/imgcodecs.hpp>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <fstream>
#include <mutex>
#include <sstream>
#include <thread>

using namespace ibrflow;
using namespace ibrflow::scene_import;
using ::testing::HasSubstr;
using ::testing::Not;

namespace {

std::string read(const fs::path& p) { return test::read_text(p); }
void write(const fs::path& p, const std::string& s) { test::write_text(p, s); }

// Replaces field `k` (0-based, whitespace separated) of line `n` (1-based).
void set_field(const fs::path& p, std::size_t n, std::size_t k, const std::string& value) {
  std::stringstream in(read(p));
  std::string line, out;
  for (std::size_t i = 1; std::getline(in, line); ++i) {
    if (i == n) {
      std::stringstream ls(line);
      std::string w, r;
      for (std::size_t j = 0; ls >> w; ++j) r += (j ? " " : "") + (j == k ? value : w);
      line = r;
    }
    out += line + "\n";
  }
  write(p, out);
}

void make_fifo(const fs::path& p) {
  fs::remove(p);
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0) << std::strerror(errno);
}

// Code that blocked on a FIFO (as the readers did) would hang the test until
// ctest's timeout; this opens each FIFO for writing after a while instead,
// so the reader sees an empty file and the test fails on its message.
class FifoUnblocker {
 public:
  explicit FifoUnblocker(std::vector<fs::path> fifos) : fifos_(std::move(fifos)), t_([this] { run(); }) {}
  ~FifoUnblocker() {
    {
      std::lock_guard l(m_);
      done_ = true;
    }
    cv_.notify_all();
    t_.join();
  }

 private:
  void run() {
    std::unique_lock l(m_);
    while (!done_) {
      if (cv_.wait_for(l, std::chrono::seconds(5), [&] { return done_; })) return;
      for (const auto& f : fifos_)
        if (const int fd = ::open(f.c_str(), O_WRONLY | O_NONBLOCK); fd >= 0) ::close(fd);
    }
  }
  std::vector<fs::path> fifos_;
  std::mutex m_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread t_;
};

class Hardening : public ::testing::Test {
 protected:
  void SetUp() override {
    scene = test::make_scene({.views = 3, .points = 20});
    test::write_images(scene, tmp / "images");
    export_colmap_text(scene, tmp / "text");
    export_colmap_binary(scene, tmp / "bin");
  }
  std::string error(const fs::path& path, bool load_images = false, const fs::path& images = {}) {
    ImportOptions o;
    o.load_images = load_images;
    o.images_dir = images;
    return test::data_error([&] { import_scene(path, o); });
  }
  test::TempDir tmp;
  data::Scene scene;
};

// write_colmap_text's layout: 3 (cameras) / 4 (images, points) comment lines first.
constexpr std::size_t kFirstCamera = 4, kFirstImage = 5, kFirstPoint = 4;

}  // namespace

// Item 12: ids and sizes wrapped through int (4294967297 became camera 1;
// 99999999999 became 1215752191 pixels).
TEST_F(Hardening, ColmapTextIdsAndSizesOutOfRangeAreRefused) {
  const fs::path cams = tmp / "text" / "cameras.txt", images = tmp / "text" / "images.txt";
  const std::string c = read(cams), im = read(images), pts = read(tmp / "text" / "points3D.txt");
  set_field(cams, kFirstCamera, 0, "4294967297");
  EXPECT_THAT(error(tmp / "text"), HasSubstr("cameras.txt line 4: CAMERA_ID 4294967297 is outside 0..2147483647"));
  write(cams, c);
  set_field(cams, kFirstCamera, 2, "99999999999");
  EXPECT_THAT(error(tmp / "text"),
              HasSubstr("cameras.txt line 4: camera 1 size 99999999999x120: WIDTH and HEIGHT must be in 1..1048576"));
  write(cams, c);
  set_field(images, kFirstImage, 8, "4294967297");  // the image's CAMERA_ID
  EXPECT_THAT(error(tmp / "text"), HasSubstr("images.txt line 5: CAMERA_ID 4294967297 is outside 0..2147483647"));
  write(images, im);
  set_field(tmp / "text" / "points3D.txt", kFirstPoint, 9, "4294967296");  // first TRACK POINT2D_IDX
  EXPECT_THAT(error(tmp / "text"),
              HasSubstr("points3D.txt line 4: TRACK POINT2D_IDX 4294967296 is outside 0..2147483647"));
  write(tmp / "text" / "points3D.txt", pts);
  set_field(tmp / "text" / "points3D.txt", kFirstPoint, 0, "99999999999999999999");
  EXPECT_THAT(error(tmp / "text"), HasSubstr("POINT3D_ID 99999999999999999999 is outside 0..9223372036854775807"));
}

// Item 12: 1e300 was accepted, and `scene info` printed an infinite
// reprojection error.
TEST_F(Hardening, ColmapTextAbsurdMagnitudesAreRefused) {
  set_field(tmp / "text" / "images.txt", kFirstImage, 5, "1e300");  // TX
  EXPECT_THAT(error(tmp / "text"),
              HasSubstr("images.txt line 5: translation component '1e300' is out of range (|value| <= 1000000000000)"));
  export_colmap_text(scene, tmp / "text");
  set_field(tmp / "text" / "points3D.txt", kFirstPoint, 2, "-1e13");
  EXPECT_THAT(error(tmp / "text"), HasSubstr("points3D.txt line 4: point coordinate '-1e13' is out of range"));
  export_colmap_text(scene, tmp / "text");
  set_field(tmp / "text" / "cameras.txt", kFirstCamera, 4, "1e400");  // beyond double
  EXPECT_THAT(error(tmp / "text"), HasSubstr("cameras.txt line 4: camera parameter '1e400' is out of range"));
}

// The bound leaves room for real scenes far from the origin (tests/extremes
// moves one by 1e6).
TEST_F(Hardening, SceneFarFromTheOriginIsStillRead) {
  const data::Scene far = test::make_scene({.views = 3, .points = 20, .offset = Eigen::Vector3d(1e6, -1e6, 1e6)});
  test::write_images(far, tmp / "far" / "images");
  export_colmap_text(far, tmp / "far" / "text");
  export_colmap_binary(far, tmp / "far" / "bin");
  ImportOptions o;
  o.load_images = false;
  EXPECT_EQ(import_scene(tmp / "far" / "text", o).scene.cameras.size(), 3u);
  EXPECT_EQ(import_scene(tmp / "far" / "bin", o).scene.cameras.size(), 3u);
}

// Item 12, binary: ids are uint32 in the file (a negative int32 here),
// point ids uint64; sizes up to 2^30 and any finite translation passed.
TEST_F(Hardening, ColmapBinaryIdsSizesAndMagnitudesOutOfRangeAreRefused) {
  const fs::path cams = tmp / "bin" / "cameras.bin", images = tmp / "bin" / "images.bin",
                 pts = tmp / "bin" / "points3D.bin";
  const std::string c = read(cams), im = read(images), p = read(pts);
  auto patch = [](std::string s, std::size_t at, auto v) {
    std::memcpy(s.data() + at, &v, sizeof v);
    return s;
  };
  // cameras.bin: u64 count, then i32 id, i32 model, u64 width, u64 height.
  write(cams, patch(c, 8, std::uint32_t{0xFFFFFFFF}));
  EXPECT_THAT(error(tmp / "bin"), HasSubstr("cameras.bin record 1: camera id 4294967295 is outside 0..2147483647"));
  write(cams, patch(c, 16, std::uint64_t{1} << 21));
  EXPECT_THAT(error(tmp / "bin"), HasSubstr("cameras.bin record 1: camera 1 has an implausible size 2097152x120"));
  write(cams, c);
  // images.bin: u64 count, i32 id, 4 f64 q, 3 f64 t.
  write(images, patch(im, 8 + 4 + 32, 1e300));
  EXPECT_THAT(
      error(tmp / "bin"),
      HasSubstr("images.bin record 1 (image 1): translation component 1.0000000000000001e+300 is out of range"));
  write(images, im);
  // points3D.bin: u64 count, u64 id, 3 f64 xyz.
  write(pts, patch(p, 8, std::uint64_t{1} << 63));
  EXPECT_THAT(error(tmp / "bin"),
              HasSubstr("points3D.bin record 1: point id 9223372036854775808 is outside 0..9223372036854775807"));
  write(pts, patch(p, 16, -1e300));
  EXPECT_THAT(error(tmp / "bin"),
              HasSubstr("points3D.bin record 1 (point 1): coordinate -1.0000000000000001e+300 is out of range"));
}

// Item 12, Bundler: a view key wrapped through int; positions of 1e300 passed.
TEST_F(Hardening, BundlerOutOfRangeNumbersAreRefused) {
  const fs::path b = tmp / "bundler";
  test::write_images(scene, b);
  const std::string head = "# Bundle file v0.3\n1 1\n100 0 0\n1 0 0\n0 1 0\n0 0 1\n0 0 -5\n";
  write(b / "list.txt", "view_0.png\n");
  write(b / "bundle.out", head + "0 0 0\n1 2 3\n1 0 4294967296 1 1\n");
  EXPECT_THAT(error(b / "bundle.out"),
              HasSubstr("bundle.out line 10: view key 4294967296 is outside -2147483648..2147483647"));
  write(b / "bundle.out", head + "0 1e300 0\n1 2 3\n1 0 0 1 1\n");
  EXPECT_THAT(error(b / "bundle.out"), HasSubstr("bundle.out line 8: point position '1e300' is out of range"));
  write(b / "bundle.out", "# Bundle file v0.3\n4294967297 0\n");
  EXPECT_THAT(error(b / "bundle.out"),
              HasSubstr("bundle.out line 2: number of cameras 4294967297 is outside 0..2147483647"));
}

// Item 12, NeRF: w/h of 1e300 came out as "empty image size"; a
// translation of 1e300 was accepted.
TEST_F(Hardening, NerfOutOfRangeNumbersAreRefused) {
  const fs::path n = tmp / "nerf";
  fs::create_directories(n);
  test::write_images(scene, n);
  const std::string m = R"("transform_matrix": [[1,0,0,0],[0,1,0,0],[0,0,1,5],[0,0,0,1]])";
  write(n / "transforms.json",
        R"({"fl_x": 100, "w": 1e300, "h": 120, "frames": [{"file_path": "view_0.png", )" + m + "}]}");
  EXPECT_THAT(error(n),
              HasSubstr("transforms.json: 'w' 1.0000000000000001e+300 is outside 1..1048576 (image width in pixels)"));
  write(n / "transforms.json",
        R"({"fl_x": 100, "w": 160, "h": 0.2, "frames": [{"file_path": "view_0.png", )" + m + "}]}");
  EXPECT_THAT(error(n), HasSubstr("'h' 0.20000000000000001 is outside 1..1048576 (image height in pixels)"));
  write(n / "transforms.json", R"({"fl_x": 100, "w": 160, "h": 120, "frames": [{"file_path": "view_0.png",
      "transform_matrix": [[1,0,0,1e300],[0,1,0,0],[0,0,1,5],[0,0,0,1]]}]})");
  EXPECT_THAT(error(n),
              HasSubstr("transforms.json frame 0: 'transform_matrix' holds 1.0000000000000001e+300, out of range"));
}

// Item B: a FIFO named as a model file blocked the import forever.
TEST_F(Hardening, FifoModelFilesAreRefusedWithoutBlocking) {
  const fs::path ti = tmp / "text" / "images.txt", bp = tmp / "bin" / "points3D.bin";
  make_fifo(ti);
  make_fifo(bp);
  const fs::path b = tmp / "bundler", n = tmp / "nerf";
  export_bundler(scene, b);
  make_fifo(b / "list.txt");
  fs::create_directories(n);
  make_fifo(n / "transforms.json");
  FifoUnblocker unblock({ti, bp, b / "list.txt", n / "transforms.json"});
  EXPECT_THAT(error(tmp / "text"), HasSubstr("cannot read '" + ti.string() + "': is a FIFO, not a regular file"));
  EXPECT_THAT(error(tmp / "bin"), HasSubstr("points3D.bin': is a FIFO, not a regular file"));
  EXPECT_THAT(error(b / "bundle.out"), HasSubstr("list.txt': is a FIFO, not a regular file"));
  EXPECT_THAT(error(n / "transforms.json"), HasSubstr("transforms.json' is a FIFO"));
  EXPECT_THAT(error(n), HasSubstr("transforms.json' is a FIFO, not a regular file"));
}

// Item B: /dev/zero read as an empty file (or without end) and was reported
// as malformed or truncated, never as what it is.
TEST_F(Hardening, DevicesAreNamedAsDevices) {
  const fs::path n = tmp / "nerf";
  fs::create_directories(n);
  fs::create_symlink("/dev/zero", n / "transforms.json");
  EXPECT_THAT(error(n / "transforms.json"), HasSubstr("is a character device"));
  EXPECT_THAT(error(n), HasSubstr("transforms.json' is a character device, not a regular file"));
  EXPECT_THAT(error("/dev/zero"), HasSubstr("'/dev/zero' is a character device"));
  fs::remove(tmp / "bin" / "images.bin");
  fs::create_symlink("/dev/zero", tmp / "bin" / "images.bin");
  EXPECT_THAT(error(tmp / "bin"), HasSubstr("images.bin': is a character device, not a regular file"));
  EXPECT_THAT(error(tmp / "text", false, "/dev/zero"),
              HasSubstr("images folder '/dev/zero' is a character device, not a folder"));
  EXPECT_THAT(error(tmp / "text", false, tmp / "nowhere"),
              HasSubstr("images folder '" + (tmp / "nowhere").string() + "' does not exist"));
}

// Items B and 16: an image that is a folder, FIFO or device was "not found".
TEST_F(Hardening, ImagePathsThatAreNotFilesSayWhatTheyAre) {
  const fs::path img = tmp / "images" / "view_1.png";
  fs::remove(img);
  fs::create_directory(img);
  for (bool load : {false, true})
    EXPECT_THAT(error(tmp / "text", load), HasSubstr("image '" + img.string() + "' is a folder, not a regular file"));
  fs::remove(img);
  make_fifo(img);
  FifoUnblocker unblock({img});
  for (bool load : {false, true})
    EXPECT_THAT(error(tmp / "text", load), HasSubstr("image '" + img.string() + "' is a FIFO, not a regular file"));
  fs::remove(img);
  fs::create_symlink("/dev/zero", img);
  EXPECT_THAT(error(tmp / "text", true),
              HasSubstr("image '" + img.string() + "' is a character device, not a regular file"));
}

// Item 16: with no images folder the message named one file in
// sparse/images/, a folder that was only one of three guesses.
TEST_F(Hardening, MissingImagesFolderIsNamedAsAFolder) {
  const fs::path proj = tmp / "proj";
  export_colmap_binary(scene, proj / "sparse" / "0");
  const std::string e = error(proj);
  EXPECT_THAT(
      e, HasSubstr("images.bin: no images folder for its 3 images: looked for '" + (proj / "sparse/0/images").string() +
                   "', '" + (proj / "sparse/images").string() + "' and '" + (proj / "images").string() + "'"));
  EXPECT_THAT(e, Not(HasSubstr("view_")));
}

// Item 13: libjpeg only warns about a cut JPEG and pads it with grey, so it
// was imported; now refused, naming the file, whether decoded or not.
TEST_F(Hardening, TruncatedJpegIsRefused) {
  data::Scene s = scene;
  for (auto& c : s.cameras) c.name = fs::path(c.name).replace_extension(".jpg").string();
  const fs::path d = tmp / "jpg";
  test::write_images(s, d / "images");
  export_colmap_text(s, d / "text");
  ImportOptions o;
  EXPECT_EQ(import_scene(d / "text", o).images.size(), 3u);  // whole files pass
  const fs::path img = d / "images" / "view_1.jpg";
  const std::string whole = read(img);
  // A trailer after the EOI (motion photos append a video) is allowed.
  write(img, whole + std::string(3000, 'x'));
  EXPECT_EQ(import_scene(d / "text", o).images.size(), 3u);
  write(img, whole.substr(0, whole.size() * 2 / 3));
  for (bool load : {false, true}) {
    const std::string e = error(d / "text", load);
    EXPECT_THAT(e, HasSubstr("images.txt line 7: image '" + img.string() +
                             "' is a truncated JPEG: its image data ends without the end-of-image marker FF D9"));
  }
}

// Item 13's twin for PNG: libpng refuses a cut file only when decoding, so
// `scene info` (sizes from headers) passed it.
TEST_F(Hardening, TruncatedPngIsRefusedWithoutDecoding) {
  const fs::path img = tmp / "images" / "view_2.png";
  const std::string whole = read(img);
  write(img, whole.substr(0, whole.size() - 100));
  EXPECT_THAT(error(tmp / "text"), HasSubstr("image '" + img.string() + "' is a truncated PNG"));
}

// Item 13, scene form: read_scene_image and ImageSetReader::load ran imread
// on a FIFO (blocking) and said "cannot read" / "missing file" of a folder.
TEST_F(Hardening, SceneAndImageSetImagesMustBeRegularFiles) {
  data::Scene s = scene;
  std::vector<cv::Mat> images;
  for (const auto& c : s.cameras) images.push_back(cv::imread((tmp / "images" / c.name).string()));
  ArtifactWriter w(tmp / "scene", DataType::Scene);
  data::write_scene(w, s, images);
  const Artifact a = w.finish();
  const data::Scene r = data::read_scene(a);
  const fs::path img = a.file(r.cameras[0].image);
  make_fifo(img);
  {
    FifoUnblocker unblock({img});
    EXPECT_THAT(test::data_error([&] { data::read_scene_image(a, r.cameras[0]); }),
                HasSubstr("is a FIFO, not a regular file"));
  }
  ArtifactWriter iw(tmp / "set", DataType::ImageSet);
  data::write_image_set(iw, images, {"a", "b", "c"});
  const data::ImageSetReader set(iw.finish());
  const fs::path file = tmp / "set" / set.info().files[1];
  fs::remove(file);
  fs::create_directory(file);
  EXPECT_THAT(test::data_error([&] { set.load(1); }), HasSubstr("it is a folder, not a regular file"));
}

// PLY (scene form): a count whose byte size wraps (2^61 vertices x 24 bytes
// = 0 mod 2^64) passed the size check and allocated 2^61 vertices; a count
// that was not a number read as 0; non-finite values passed.
TEST_F(Hardening, PlyCountsAndValuesAreChecked) {
  const std::string mesh_head = "ply\nformat binary_little_endian 1.0\nelement vertex ";
  const std::string mesh_rest =
      "\nproperty double x\nproperty double y\nproperty double z\nelement face 0\n"
      "property list uchar int vertex_indices\nend_header\n";
  const fs::path f = tmp / "m.ply";
  write(f, mesh_head + "2305843009213693952" + mesh_rest);
  EXPECT_THAT(test::data_error([&] { data::read_mesh_ply(f); }),
              HasSubstr("truncated: the header says 2305843009213693952 vertices of 24 bytes, only 0 bytes follow it"));
  write(f, mesh_head + "three" + mesh_rest);
  EXPECT_THAT(test::data_error([&] { data::read_mesh_ply(f); }),
              HasSubstr("PLY element 'vertex' has count 'three', not a number"));
  std::string v(24, '\0');
  const double inf = std::numeric_limits<double>::infinity();
  std::memcpy(v.data() + 8, &inf, 8);
  write(f, mesh_head + "1" + mesh_rest + v);
  EXPECT_THAT(test::data_error([&] { data::read_mesh_ply(f); }), HasSubstr("vertex 0 is not finite"));
  std::vector<data::ScenePoint> pts(2);
  pts[1].X.z() = std::numeric_limits<double>::quiet_NaN();
  data::write_points_ply(tmp / "p.ply", pts);
  EXPECT_THAT(test::data_error([&] { data::read_points_ply(tmp / "p.ply"); }),
              HasSubstr("point 1 position is not finite"));
  make_fifo(tmp / "q.ply");
  FifoUnblocker unblock({tmp / "q.ply"});
  EXPECT_THAT(test::data_error([&] { data::read_points_ply(tmp / "q.ply"); }),
              HasSubstr("is a FIFO, not a regular file"));
}
