// The files a mesh names (hardening item 8: a mesh param hashed its whole
// folder; scene_mesh=/etc/passwd hashed all of /etc). Exactly these go into
// the cache key, so they must be found, and nothing else listed.
#include "ibrflow/data/mesh_refs.h"

#include "ibrflow/fsutil.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <sys/stat.h>

using namespace ibrflow;
using ibrflow::test::TempDir;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> names(const std::vector<fs::path>& refs, const fs::path& base) {
  std::vector<std::string> out;
  for (const auto& r : refs) out.push_back(r.lexically_relative(base).generic_string());
  return out;
}

TEST(MeshRefs, ObjNamesItsMaterialLibrariesAndTheirTextures) {
  TempDir t;
  fs::create_directories(t / "car" / "tex");
  write_file_atomic(t / "car" / "car.obj",
                    "# comment mtllib not.mtl\nmtllib car.mtl extra.mtl\nv 0 0 0\nusemtl paint\nf 1 1 1\n");
  write_file_atomic(t / "car" / "car.mtl",
                    "newmtl paint\nmap_Kd tex/paint.png\nmap_Bump -bm 0.5 tex/bump.png\nbump tex/bump.png\n");
  write_file_atomic(t / "car" / "tex" / "paint.png", "png");
  write_file_atomic(t / "car" / "unrelated.png", "not named");
  ASSERT_EQ(::mkfifo((t / "car" / "pipe").c_str(), 0600), 0);  // beside the mesh, never read
  const auto refs = data::mesh_references(t / "car" / "car.obj");
  EXPECT_EQ(names(refs, t / "car"),
            (std::vector<std::string>{"car.mtl", "tex/paint.png", "tex/bump.png", "extra.mtl"}));
}

TEST(MeshRefs, GltfNamesBuffersAndImagesButNotDataUris) {
  TempDir t;
  write_file_atomic(t / "m.gltf",
                    R"({"buffers": [{"uri": "m.bin"}, {"uri": "data:application/octet-stream;base64,AAAA"}],
      "images": [{"uri": "tex%20a.png"}, {"bufferView": 0}]})");
  EXPECT_EQ(names(data::mesh_references(t / "m.gltf"), t.path()), (std::vector<std::string>{"m.bin", "tex a.png"}));
}

TEST(MeshRefs, OtherFormatsAndUnreadableFilesNameNothing) {
  TempDir t;
  write_file_atomic(t / "m.ply", "ply\n");
  EXPECT_TRUE(data::mesh_references(t / "m.ply").empty());
  EXPECT_TRUE(data::mesh_references(t / "missing.obj").empty());
  ASSERT_EQ(::mkfifo((t / "pipe.obj").c_str(), 0600), 0);
  EXPECT_TRUE(data::mesh_references(t / "pipe.obj").empty());  // and it did not block
  write_file_atomic(t / "bad.gltf", std::string(1000, '['));
  EXPECT_TRUE(data::mesh_references(t / "bad.gltf").empty());
}

}  // namespace
