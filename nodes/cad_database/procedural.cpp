#include "ibrflow/cad_database/procedural.h"

#include <Eigen/Core>

#include <cmath>
#include <fstream>
#include <stdexcept>

namespace ibrflow::cad_database {
namespace fs = std::filesystem;
namespace {

using Eigen::Vector3d;
constexpr double kPi = 3.14159265358979323846;

// OBJ text in the TORCS frame; geometry built Z up (x length, y width).
struct ObjWriter {
  std::ofstream& o;
  int n = 0;
  void use(const char* material) { o << "usemtl " << material << '\n'; }
  int vertex(const Vector3d& p) {
    o << "v " << p.x() << ' ' << p.z() << ' ' << -p.y() << '\n';
    return ++n;
  }
  void face(const std::vector<int>& idx) {
    o << 'f';
    for (int i : idx) o << ' ' << i;
    o << '\n';
  }
  // A convex polygon in the (x, z) plane extruded from y0 to y1.
  void prism(const std::vector<std::array<double, 2>>& xz, double y0, double y1, const char* sides,
             const std::vector<const char*>& ring = {}) {
    std::vector<int> a, b;
    for (const auto& p : xz) a.push_back(vertex({p[0], y0, p[1]}));
    for (const auto& p : xz) b.push_back(vertex({p[0], y1, p[1]}));
    use(sides);
    face(a);
    face(b);
    for (std::size_t i = 0; i < xz.size(); ++i) {
      const std::size_t j = (i + 1) % xz.size();
      if (!ring.empty()) use(ring[i % ring.size()]);
      face({a[i], a[j], b[j], b[i]});
    }
  }
  void wheel(const Vector3d& c, double r, double w) {
    use("tyre");
    std::vector<int> a, b;
    constexpr int kSeg = 16;
    for (int k = 0; k < kSeg; ++k) {
      const double t = 2 * kPi * k / kSeg;
      a.push_back(vertex(c + Vector3d(r * std::cos(t), -0.5 * w, r * std::sin(t))));
      b.push_back(vertex(c + Vector3d(r * std::cos(t), 0.5 * w, r * std::sin(t))));
    }
    face(a);
    face(b);
    for (int k = 0; k < kSeg; ++k) face({a[k], a[(k + 1) % kSeg], b[(k + 1) % kSeg], b[k]});
  }
};

}  // namespace

std::vector<CarShape> procedural_car_shapes() {
  std::vector<CarShape> s(6);
  s[0] = {"sedan", 4.6, 1.8, 1.45, 0.3, 0.56, 0.24, 0.68, 0.1, 0.32, {0.55f, 0.06f, 0.05f}};
  s[1] = {"hatchback", 3.9, 1.72, 1.48, 0.28, 0.55, 0.06, 0.66, 0.07, 0.3, {0.05f, 0.12f, 0.45f}};
  s[2] = {"van", 4.9, 1.95, 1.95, 0.32, 0.45, 0.05, 0.8, 0.02, 0.33, {0.75f, 0.75f, 0.72f}};
  s[3] = {"suv", 4.5, 1.88, 1.72, 0.38, 0.58, 0.1, 0.72, 0.05, 0.38, {0.08f, 0.3f, 0.12f}};
  s[4] = {"pickup", 5.2, 1.9, 1.8, 0.4, 0.55, 0.42, 0.72, 0.04, 0.38, {0.6f, 0.45f, 0.1f}};
  s[5] = {"coupe", 4.3, 1.78, 1.3, 0.26, 0.55, 0.3, 0.7, 0.16, 0.31, {0.12f, 0.12f, 0.13f}};
  return s;
}

fs::path write_procedural_car(const fs::path& dir, const CarShape& c) {
  if (!(c.length > 0 && c.width > 0 && c.height > c.sill && c.belt > 0 && c.belt < 1 && c.cabin_front > c.cabin_rear &&
        c.roof_inset >= 0 && c.cabin_front - c.cabin_rear > 2 * c.roof_inset))
    throw std::invalid_argument("car shape '" + c.name + "' has inconsistent proportions");
  const fs::path folder = dir / c.name;
  fs::create_directories(folder);
  {
    std::ofstream m(folder / "model.mtl");
    m << "newmtl paint\nKd " << c.paint[0] << ' ' << c.paint[1] << ' ' << c.paint[2] << "\n";
    m << "newmtl glass\nKd 0.03 0.035 0.04\n";
    m << "newmtl tyre\nKd 0.02 0.02 0.02\n";
    m << "newmtl lights\nKd 0.9 0.85 0.6\n";
  }
  std::ofstream o(folder / "model.obj");
  if (!o) throw std::runtime_error("cannot write " + (folder / "model.obj").string());
  o << "# procedural car '" << c.name << "' (ibrflow): metres, +Y up, length along X\nmtllib model.mtl\n";
  ObjWriter w{o};
  const double L = c.length, W = c.width, H = c.height, belt = c.sill + c.belt * (H - c.sill);
  const double x0 = -0.5 * L, x1 = 0.5 * L;
  // Body: bonnet sloping to the front, a short bevel at the rear; the front
  // face carries the lights so front and back differ.
  w.prism({{x0, c.sill},
           {x1, c.sill},
           {x1, belt - 0.18 * (belt - c.sill)},
           {x1 - 0.06 * L, belt},
           {x0 + 0.03 * L, belt},
           {x0, belt - 0.1 * (belt - c.sill)}},
          -0.5 * W, 0.5 * W, "paint", {"paint", "lights", "paint", "paint", "paint", "paint"});
  // Cabin: glass sides, windscreen and rear window, a painted roof.
  const double cr = x0 + c.cabin_rear * L, cf = x0 + c.cabin_front * L;
  const double rr = cr + c.roof_inset * L, rf = cf - 1.6 * c.roof_inset * L;
  w.prism({{cr, belt}, {cf, belt}, {std::max(rf, rr + 0.05), H}, {rr, H}}, -0.46 * W, 0.46 * W, "glass",
          {"paint", "glass", "paint", "glass"});
  const double r = c.wheel_radius;
  for (double x : {x0 + 0.18 * L, x1 - 0.18 * L})
    for (double y : {-0.5 * W + 0.13, 0.5 * W - 0.13}) w.wheel({x, y, r}, r, 0.24);
  return folder / "model.obj";
}

}  // namespace ibrflow::cad_database
