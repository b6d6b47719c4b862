#include "ibrflow/scene_import/mesh_io.h"

#include "ibrflow/data/image_set.h"  // DataError
#include "ibrflow/fsutil.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <functional>

namespace ibrflow::scene_import {

namespace {

const aiScene* load(Assimp::Importer& imp, const std::filesystem::path& file, unsigned flags) {
  // Assimp opens the file itself, so it is checked here: a FIFO would block
  // it, a device would stream forever.
  std::string problem = regular_file_problem(file);
  if (problem.rfind("does not exist", 0) == 0) problem = "file not found" + problem.substr(14);
  if (!problem.empty()) throw data::DataError("'" + printable(file.string()) + "': " + problem);
  const aiScene* s = imp.ReadFile(file.string(), flags);
  if (!s) throw data::DataError("'" + file.string() + "': " + imp.GetErrorString());
  return s;
}

// Each mesh with the world transform of every node that places it (so
// instanced meshes come out once per instance); meshes no node references,
// as PLY point clouds are, once as they are. (aiProcess_PreTransformVertices
// would do this but refuses files whose meshes are all unreferenced.)
void for_each_placed_mesh(const aiScene* s, const std::function<void(const aiMesh&, const aiMatrix4x4&)>& fn) {
  std::vector<bool> placed(s->mNumMeshes, false);
  std::function<void(const aiNode*, aiMatrix4x4)> walk = [&](const aiNode* n, aiMatrix4x4 m) {
    m = m * n->mTransformation;
    for (unsigned i = 0; i < n->mNumMeshes; ++i)
      if (n->mMeshes[i] < s->mNumMeshes) {
        placed[n->mMeshes[i]] = true;
        fn(*s->mMeshes[n->mMeshes[i]], m);
      }
    for (unsigned i = 0; i < n->mNumChildren; ++i) walk(n->mChildren[i], m);
  };
  if (s->mRootNode) walk(s->mRootNode, aiMatrix4x4());
  for (unsigned i = 0; i < s->mNumMeshes; ++i)
    if (!placed[i]) fn(*s->mMeshes[i], aiMatrix4x4());
}

Eigen::Vector3d world(const aiMatrix4x4& m, const aiVector3D& v) {
  const aiVector3D w = m * v;
  return {w.x, w.y, w.z};
}

std::uint8_t to_byte(float c) { return static_cast<std::uint8_t>(std::clamp(std::lround(c * 255.0f), 0L, 255L)); }

}  // namespace

data::TriMesh read_mesh(const std::filesystem::path& file) {
  Assimp::Importer imp;
  const aiScene* s = load(imp, file, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  data::TriMesh m;
  for_each_placed_mesh(s, [&](const aiMesh& a, const aiMatrix4x4& T) {
    const int base = static_cast<int>(m.vertices.size());
    for (unsigned v = 0; v < a.mNumVertices; ++v) m.vertices.push_back(world(T, a.mVertices[v]));
    for (unsigned f = 0; f < a.mNumFaces; ++f) {
      const aiFace& face = a.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by Triangulate
      m.faces.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                           base + static_cast<int>(face.mIndices[2]));
    }
  });
  if (m.faces.empty()) throw data::DataError("'" + file.string() + "': no triangles in the file");
  for (const auto& v : m.vertices)
    if (!v.allFinite()) throw data::DataError("'" + file.string() + "': a vertex is not finite");
  return m;
}

std::vector<data::ScenePoint> read_point_cloud(const std::filesystem::path& file) {
  Assimp::Importer imp;
  const aiScene* s = load(imp, file, 0);
  std::vector<data::ScenePoint> pts;
  for_each_placed_mesh(s, [&](const aiMesh& a, const aiMatrix4x4& T) {
    const bool colours = a.HasVertexColors(0);
    for (unsigned v = 0; v < a.mNumVertices; ++v) {
      data::ScenePoint p;
      p.X = world(T, a.mVertices[v]);
      if (!p.X.allFinite())
        throw data::DataError("'" + file.string() + "': vertex " + std::to_string(v) + " is not finite");
      if (colours) {
        const aiColor4D& c = a.mColors[0][v];
        p.rgb = {to_byte(c.r), to_byte(c.g), to_byte(c.b)};
      }
      pts.push_back(std::move(p));
    }
  });
  return pts;
}

}  // namespace ibrflow::scene_import
