// Mesh files -> SceneModel (Assimp + OpenCV), ground ray casts, camera path.
#include "ibrflow/scene_assets/assets.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/node.h"
#include "ibrflow/scene_synthetic/rng.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>
#include <cstdio>
#include <map>

namespace ibrflow::scene_assets {
namespace {

using Eigen::Vector3d;
using scene_synthetic::MeshPart;
using scene_synthetic::SceneModel;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDarkLuma = 0.25;  // car faces darker than this are glass

Vector3d up_frame(const aiVector3D& v, bool y_up) { return y_up ? Vector3d(v.x, -v.z, v.y) : Vector3d(v.x, v.y, v.z); }
std::array<float, 3> f3(const Vector3d& v) {
  return {static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z())};
}
Vector3d d3(const std::array<float, 3>& v) { return {v[0], v[1], v[2]}; }

std::string lower(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Rows flipped: OBJ/glTF v = 0 is the bottom of the image, Texture rows start at v = 0.
// `opaque`: the alpha channel is no cut-out (TORCS car skins keep their
// reflection mask there, and cutting it out leaves a car of scattered
// fragments).
scene_synthetic::Texture read_texture(const std::filesystem::path& file, const std::string& material, cv::Mat& luma,
                                      bool opaque) {
  if (const std::string why = regular_file_problem(file); !why.empty())
    throw NodeError("material '" + material + "': its texture '" + file.string() + "' " + why);
  // Unchanged: a texture's alpha (TORCS tree billboards) cuts its surface out.
  cv::Mat img = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (img.empty()) throw NodeError("material '" + material + "': cannot read its texture " + file.string());
  if (img.depth() != CV_8U) img.convertTo(img, CV_8U, img.depth() == CV_16U ? 1.0 / 257.0 : 1.0);
  cv::Mat rgba;
  if (img.channels() == 4) {
    cv::cvtColor(img, rgba, cv::COLOR_BGRA2RGBA);
    cv::cvtColor(img, luma, cv::COLOR_BGRA2GRAY);
  } else if (img.channels() == 3) {
    cv::cvtColor(img, rgba, cv::COLOR_BGR2RGBA);
    cv::cvtColor(img, luma, cv::COLOR_BGR2GRAY);
  } else if (img.channels() == 1) {
    cv::cvtColor(img, rgba, cv::COLOR_GRAY2RGBA);
    luma = img.clone();
  } else {
    throw NodeError("material '" + material + "': texture " + file.string() + " has " + std::to_string(img.channels()) +
                    " channels; 1, 3 or 4 are read");
  }
  if (opaque) {
    std::vector<cv::Mat> ch;
    cv::split(rgba, ch);
    ch[3].setTo(255);
    cv::merge(ch, rgba);
  }
  cv::flip(rgba, rgba, 0);
  scene_synthetic::Texture t;
  t.name = file.filename().string();
  t.width = rgba.cols;
  t.height = rgba.rows;
  t.rgba.assign(rgba.data, rgba.data + rgba.total() * 4);
  return t;
}

// Luma in [0, 1] at (u, v), wrapped like the renderer's repeat sampling.
double luma_at(const cv::Mat& luma, double u, double v) {
  const auto wrap = [](double t, int n) {
    const int i = static_cast<int>(std::floor((t - std::floor(t)) * n));
    return std::clamp(i, 0, n - 1);
  };
  // Image row 0 is v = 1.
  return luma.at<std::uint8_t>(luma.rows - 1 - wrap(v, luma.rows), wrap(u, luma.cols)) / 255.0;
}

}  // namespace

SceneModel load_mesh(const std::filesystem::path& file, Role role, bool y_up) {
  if (!std::filesystem::exists(file)) throw NodeError("mesh file not found: " + file.string());
  Assimp::Importer imp;
  const aiScene* sc = imp.ReadFile(file.string(), aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (!sc || !sc->mRootNode || sc->mNumMeshes == 0)
    throw NodeError("cannot read mesh " + file.string() + ": " + imp.GetErrorString());
  SceneModel m;
  std::map<std::string, int> tex_index;
  std::map<std::string, cv::Mat> tex_luma;
  for (unsigned mi = 0; mi < sc->mNumMeshes; ++mi) {
    const aiMesh* a = sc->mMeshes[mi];
    const aiMaterial* mat = sc->mMaterials[a->mMaterialIndex];
    aiString name_ai;
    mat->Get(AI_MATKEY_NAME, name_ai);
    const std::string name = name_ai.C_Str();
    aiColor3D kd(1, 1, 1);
    mat->Get(AI_MATKEY_COLOR_DIFFUSE, kd);
    int tex = -1;
    const double kd_luma = 0.299 * kd.r + 0.587 * kd.g + 0.114 * kd.b;
    const cv::Mat* luma = nullptr;
    aiString tpath;
    const bool textured = mat->GetTexture(aiTextureType_DIFFUSE, 0, &tpath) == AI_SUCCESS;
    if (textured) {
      const auto tfile = (file.parent_path() / tpath.C_Str()).lexically_normal().string();
      if (!tex_index.count(tfile)) {
        cv::Mat l;
        m.textures.push_back(read_texture(tfile, name, l, role == Role::kCar));
        tex_index[tfile] = static_cast<int>(m.textures.size()) - 1;
        tex_luma[tfile] = l;
      }
      tex = tex_index[tfile];
      luma = &tex_luma[tfile];
    }
    // Kd tints only untextured materials: TORCS exports Kd 0.4 beside full textures.
    const std::array<float, 3> colour =
        textured ? std::array<float, 3>{1, 1, 1} : std::array<float, 3>{kd.r, kd.g, kd.b};
    // Two parts per mesh, split per face: scene by normal (facade / ground),
    // cars by darkness (paint / window), since TORCS cars map body and
    // windows into one texture.
    MeshPart parts[2];
    for (auto& p : parts) {
      p.name = name;
      p.texture = tex;
    }
    const std::string lname = lower(name);
    const bool glass_name = lname.find("glass") != std::string::npos || lname.find("window") != std::string::npos;
    if (role == Role::kScene) {
      parts[0].material = scene_synthetic::kFacade;
      parts[1].material = scene_synthetic::kGround;
    } else {
      parts[0].material = scene_synthetic::kCarPaint;
      parts[0].shading = scene_synthetic::Shading::kPaint;
      parts[1].material = scene_synthetic::kCarWindow;
      parts[1].shading = scene_synthetic::Shading::kGlass;
    }
    // Car face darkness, then relative to the mesh's median face: a dark
    // paint texture must not turn the whole car into glass.
    if (a->mNumFaces == 0) continue;
    std::vector<double> face_luma(a->mNumFaces, kd_luma);
    if (role == Role::kCar && luma && a->HasTextureCoords(0)) {
      for (unsigned f = 0; f < a->mNumFaces; ++f) {
        const aiFace& face = a->mFaces[f];
        double u = 0, v = 0;
        for (unsigned k = 0; k < face.mNumIndices; ++k) {
          u += a->mTextureCoords[0][face.mIndices[k]].x / face.mNumIndices;
          v += a->mTextureCoords[0][face.mIndices[k]].y / face.mNumIndices;
        }
        face_luma[f] = luma_at(*luma, u, v);
      }
    }
    std::vector<double> sorted = face_luma;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double dark = std::min(kDarkLuma, 0.5 * sorted[sorted.size() / 2]);
    for (unsigned f = 0; f < a->mNumFaces; ++f) {
      const aiFace& face = a->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines left by Triangulate
      Vector3d p[3];
      for (int k = 0; k < 3; ++k) p[k] = up_frame(a->mVertices[face.mIndices[k]], y_up);
      const Vector3d fn = (p[1] - p[0]).cross(p[2] - p[0]);
      if (fn.norm() == 0) continue;
      bool second = false;
      if (role == Role::kScene) {
        second = std::abs(fn.normalized().z()) > std::sqrt(0.5);
      } else {
        second = glass_name || face_luma[f] < (luma ? dark : kDarkLuma);
      }
      MeshPart& part = parts[second ? 1 : 0];
      for (int k = 0; k < 3; ++k) {
        const unsigned vi = face.mIndices[k];
        scene_synthetic::Vertex v;
        v.position = f3(p[k]);
        v.normal = f3(a->HasNormals() ? up_frame(a->mNormals[vi], y_up) : fn.normalized());
        if (a->HasTextureCoords(0)) v.uv = {a->mTextureCoords[0][vi].x, a->mTextureCoords[0][vi].y};
        v.colour = colour;
        part.indices.push_back(static_cast<std::uint32_t>(part.vertices.size()));
        part.vertices.push_back(v);
      }
    }
    for (auto& p : parts)
      if (!p.indices.empty()) m.parts.push_back(std::move(p));
  }
  if (m.parts.empty()) throw NodeError("mesh " + file.string() + " has no triangles");
  return m;
}

void append(SceneModel& dst, const SceneModel& src, const Eigen::Affine3d& xf) {
  const int offset = static_cast<int>(dst.textures.size());
  dst.textures.insert(dst.textures.end(), src.textures.begin(), src.textures.end());
  const Eigen::Matrix3d nxf = xf.linear().inverse().transpose();
  for (MeshPart p : src.parts) {
    if (p.texture >= 0) p.texture += offset;
    for (auto& v : p.vertices) {
      v.position = f3(xf * d3(v.position));
      v.normal = f3((nxf * d3(v.normal)).normalized());
    }
    dst.parts.push_back(std::move(p));
  }
}

Eigen::AlignedBox3d bounds(const SceneModel& m) {
  Eigen::AlignedBox3d b;
  for (const auto& p : m.parts)
    for (const auto& v : p.vertices) b.extend(d3(v.position));
  return b;
}

std::optional<double> ground_height(const SceneModel& m, double x, double y) {
  std::optional<double> best;
  for (const auto& p : m.parts) {
    for (std::size_t i = 0; i + 2 < p.indices.size(); i += 3) {
      const Vector3d a = d3(p.vertices[p.indices[i]].position), b = d3(p.vertices[p.indices[i + 1]].position),
                     c = d3(p.vertices[p.indices[i + 2]].position);
      const Vector3d n = (b - a).cross(c - a);
      if (n.norm() == 0 || std::abs(n.normalized().z()) <= 0.5) continue;
      // Barycentric test in the XY plane, then the plane's z there.
      const double d = (b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y());
      const double u = ((x - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (y - a.y())) / d;
      const double v = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / d;
      if (u < 0 || v < 0 || u + v > 1) continue;
      const double z = a.z() + u * (b.z() - a.z()) + v * (c.z() - a.z());
      if (!best || z > *best) best = z;
    }
  }
  return best;
}

double ground_at(const PathSpec& p, const SceneModel& scene, double x, double y) {
  if (!p.raycast_ground) return p.ground;
  const auto z = ground_height(scene, x, y);
  if (!z) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "no ground under (%.2f, %.2f): move the path or set ground_raycast false and "
                  "ground_height",
                  x, y);
    throw NodeError(buf);
  }
  return *z;
}

std::vector<scene_synthetic::PathView> camera_path(const PathSpec& p, const SceneModel& scene) {
  scene_synthetic::Rng rng(p.seed, 12);
  const double f = 0.5 * std::hypot(p.width, p.height_px) / std::tan(0.5 * p.fov_deg * kPi / 180);
  std::vector<scene_synthetic::PathView> out;
  const Vector3d look = p.look_dir.normalized();
  for (int k = 0; k < p.views; ++k) {
    const double t = static_cast<double>(k) / (p.views - 1);
    Vector3d C = p.start + t * (p.end - p.start) + Vector3d(rng.normal(0, 0.05), rng.normal(0, 0.05), 0);
    if (p.height > 0) C.z() = ground_at(p, scene, C.x(), C.y()) + p.height + rng.normal(0, 0.02);
    // Hand-held: the aim wanders by a degree or so.
    const Vector3d fwd = (look + Vector3d(rng.normal(0, 0.02), rng.normal(0, 0.02), rng.normal(0, 0.02))).normalized();
    const Vector3d right = fwd.cross(Vector3d::UnitZ()).normalized();
    const Vector3d down = fwd.cross(right);
    scene_synthetic::StreetSpec split;  // the synthetic node's split and naming
    split.views = p.views;
    split.heldout_every = p.heldout_every;
    split.width = p.width;
    split.height = p.height_px;
    out.push_back(scene_synthetic::path_view(split, k, C, right, down, fwd, f));
  }
  return out;
}

std::vector<double> row_offsets(const std::vector<double>& lengths, double spacing, double gap) {
  if (!(gap >= 0) || !std::isfinite(gap)) throw std::invalid_argument("car gap must be >= 0");
  for (double l : lengths)
    if (!(l >= 0) || !std::isfinite(l)) throw std::invalid_argument("car length must be finite and >= 0");
  std::vector<double> at(lengths.size(), 0.0);
  for (std::size_t i = 1; i < lengths.size(); ++i)
    at[i] = at[i - 1] + std::max(spacing, 0.5 * (lengths[i - 1] + lengths[i]) + gap);
  if (!at.empty()) {
    const double shift = 0.5 * (at.front() + at.back());
    for (double& a : at) a -= shift;
  }
  return at;
}

}  // namespace ibrflow::scene_assets
