#include "ibrflow/cad_database/build.h"

#include "ibrflow/cad_database/hog.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/data/objects.h"
#include "ibrflow/fsutil.h"
#include "ibrflow/node.h"
#include "ibrflow/scene_assets/assets.h"
#include "ibrflow/scene_synthetic/render.h"

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

namespace ibrflow::cad_database {
namespace fs = std::filesystem;
namespace {

bool is_mesh_file(const fs::path& p) {
  static const std::set<std::string> kExt{".obj", ".ply", ".gltf", ".glb", ".off", ".stl", ".dae", ".3ds", ".fbx"};
  std::string e = p.extension().string();
  for (auto& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return kExt.count(e) != 0;
}

std::string model_name(const fs::path& file) {
  return file.stem() == "model" ? file.parent_path().filename().string() : file.stem().string();
}

}  // namespace

ViewGrid view_grid(const BuildOptions& o) {
  ViewGrid g;
  g.azimuth_step_deg = o.azimuth_step_deg;
  g.elevations_deg.clear();
  if (!(o.elevation_step_deg > 0)) throw NodeError("param 'elevation_step_deg' must be > 0");
  if (o.elevation_max_deg < o.elevation_min_deg)
    throw NodeError("param 'elevation_max_deg' is below 'elevation_min_deg'");
  for (double e = o.elevation_min_deg; e <= o.elevation_max_deg + 1e-9; e += o.elevation_step_deg)
    g.elevations_deg.push_back(e);
  return g;
}

std::vector<fs::path> model_files(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) return {path};
  std::vector<fs::path> out;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(path, ec)) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const auto& e : entries) {
    if (fs::is_regular_file(e, ec) && is_mesh_file(e)) {
      out.push_back(e);
    } else if (fs::is_directory(e, ec)) {
      std::vector<fs::path> inner;
      for (const auto& f : fs::directory_iterator(e, ec))
        if (fs::is_regular_file(f.path(), ec) && is_mesh_file(f.path())) inner.push_back(f.path());
      std::sort(inner.begin(), inner.end());
      const auto named =
          std::find_if(inner.begin(), inner.end(), [](const fs::path& p) { return p.stem() == "model"; });
      if (named != inner.end())
        out.push_back(*named);
      else if (!inner.empty())
        out.push_back(inner.front());
    }
  }
  return out;
}

EdgeCounts edge_counts(const scene_synthetic::SceneModel& m, double weld) {
  std::map<std::array<long long, 3>, int> ids;
  const auto id = [&](const std::array<float, 3>& p) {
    const std::array<long long, 3> k{std::llround(p[0] / weld), std::llround(p[1] / weld), std::llround(p[2] / weld)};
    return ids.emplace(k, static_cast<int>(ids.size())).first->second;
  };
  std::map<std::pair<int, int>, int> uses;
  for (const auto& part : m.parts)
    for (std::size_t i = 0; i + 2 < part.indices.size(); i += 3) {
      const int v[3] = {id(part.vertices[part.indices[i]].position), id(part.vertices[part.indices[i + 1]].position),
                        id(part.vertices[part.indices[i + 2]].position)};
      for (int k = 0; k < 3; ++k) {
        const int a = v[k], b = v[(k + 1) % 3];
        if (a != b) ++uses[{std::min(a, b), std::max(a, b)}];
      }
    }
  EdgeCounts c;
  c.edges = static_cast<long>(uses.size());
  for (const auto& [e, n] : uses) {
    if (n == 1) ++c.boundary;
    if (n > 2) ++c.non_manifold;
  }
  return c;
}

NormalisedModel normalise_model(const fs::path& file, const BuildOptions& o) {
  if (const std::string why = regular_file_problem(file); !why.empty())
    throw NodeError("model '" + file.string() + "' " + why);
  if (!(o.scale > 0) || !std::isfinite(o.scale)) throw NodeError("param 'scale' must be > 0");
  scene_synthetic::SceneModel raw = scene_assets::load_mesh(file, scene_assets::Role::kCar, o.y_up);
  const Eigen::AlignedBox3d b0 = scene_assets::bounds(raw);
  const Eigen::Vector3d s0 = b0.sizes();
  bool turn = false;  // file y -> model x
  if (o.length_axis == "auto")
    turn = s0.y() > s0.x();
  else if (o.length_axis == "y")
    turn = true;
  else if (o.length_axis != "x")
    throw NodeError("param 'length_axis' is '" + o.length_axis + "'; auto, x or y");
  Eigen::Affine3d xf = Eigen::Affine3d::Identity();
  if (turn) xf.rotate(Eigen::AngleAxisd(0.5 * 3.14159265358979323846, Eigen::Vector3d::UnitZ()));
  xf.scale(o.scale);
  // Then the ground contact centred at the origin.
  Eigen::AlignedBox3d b1;
  for (const Eigen::Vector3d& corner :
       {b0.corner(Eigen::AlignedBox3d::BottomLeftFloor), b0.corner(Eigen::AlignedBox3d::TopRightCeil),
        b0.corner(Eigen::AlignedBox3d::BottomRightFloor), b0.corner(Eigen::AlignedBox3d::TopLeftCeil)})
    b1.extend(xf * corner);
  Eigen::Affine3d shift = Eigen::Affine3d::Identity();
  shift.translate(Eigen::Vector3d(-b1.center().x(), -b1.center().y(), -b1.min().z()));
  xf = shift * xf;
  NormalisedModel m;
  scene_assets::append(m.mesh, raw, xf);
  const Eigen::Vector3d dims = scene_assets::bounds(m.mesh).sizes();
  const char* axes = "xyz";
  for (int k = 0; k < 3; ++k)
    if (!(dims[k] > 1e-6) || !std::isfinite(dims[k]))
      throw NodeError("model '" + file.string() + "' is degenerate: no extent along its " + std::string(1, axes[k]) +
                      " axis (" + std::to_string(dims[k]) + " m)");
  Eigen::Matrix4d up = Eigen::Matrix4d::Identity();
  if (o.y_up) up.block<3, 3>(0, 0) << 1, 0, 0, 0, 0, -1, 0, 1, 0;  // (x, y, z) -> (x, -z, y), as the loader
  m.info.name = model_name(file);
  m.info.file = file.string();
  m.info.dimensions = dims;
  m.info.file_to_model = xf.matrix() * up;
  m.info.triangles = static_cast<int>(m.mesh.triangle_count());
  m.info.textured = !m.mesh.textures.empty();
  const EdgeCounts e = edge_counts(m.mesh);
  m.info.boundary_edges = e.boundary;
  m.info.non_manifold_edges = e.non_manifold;
  if (!m.info.textured) m.info.warnings.push_back("untextured: rendered in its material colours");
  if (e.boundary) m.info.warnings.push_back(std::to_string(e.boundary) + " open border edges");
  if (e.non_manifold) m.info.warnings.push_back(std::to_string(e.non_manifold) + " non-manifold edges");
  if (dims.x() > 30 || dims.x() < 0.5)
    m.info.warnings.push_back("length " + std::to_string(dims.x()) + " m is not a car's: check param 'scale'");
  return m;
}

void render_model(NormalisedModel& m, int index, const std::vector<Viewpoint>& views, int size, double distance,
                  ArtifactWriter& out, std::vector<float>& descriptors, const std::function<void()>& tick) {
  scene_synthetic::Renderer renderer(m.mesh);
  data::write_mesh_ply(out.path(mesh_file(index)), m.mesh.to_trimesh());
  for (const Viewpoint& v : views) {
    const data::Camera cam = render_camera(m.info.dimensions, v, size, distance);
    m.info.focal = cam.fx;
    const scene_synthetic::ViewRender r = renderer.render(cam);
    const cv::Mat mask = r.material > 0;
    const std::string s = render_stem(index, v.index);
    if (!cv::imwrite(out.path(s + ".png").string(), r.rgb) || !cv::imwrite(out.path(s + ".mask.png").string(), mask))
      throw NodeError("cannot write the renders of model '" + m.info.name + "' to " + out.dir().string());
    data::write_npy<float>(out.path(s + ".depth.npy"), {std::size_t(size), std::size_t(size)}, r.depth.ptr<float>());
    const std::vector<float> d = shape_descriptor(r.rgb, cv::boundingRect(mask), mask);
    descriptors.insert(descriptors.end(), d.begin(), d.end());
    if (tick) tick();
  }
}

json model_to_json(const CadModel& m) {
  return {{"index", m.index},
          {"name", m.name},
          {"file", m.file},
          {"dimensions", {m.dimensions.x(), m.dimensions.y(), m.dimensions.z()}},
          {"file_to_model", data::matrix_to_json(m.file_to_model)},
          {"triangles", m.triangles},
          {"textured", m.textured},
          {"boundary_edges", m.boundary_edges},
          {"non_manifold_edges", m.non_manifold_edges},
          {"warnings", m.warnings},
          {"focal", m.focal}};
}

}  // namespace ibrflow::cad_database
