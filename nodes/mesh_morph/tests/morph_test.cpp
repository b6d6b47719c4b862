// The morph on rendered views with a known answer: the hull of another
// procedural model (a sedan) placed where the street's suv stands is pulled
// toward the suv's silhouettes, so its IoU with the suv's true pixels rises;
// a hull without edges to match stays the posed hull.
#include "ibrflow/mesh_morph/morph.h"
#include "ibrflow/mesh_semiconvex/hull.h"
#include "ibrflow/pose_align/raster.h"
#include "ibrflow_test/car_street.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace ibrflow;
using namespace ibrflow::mesh_morph;

namespace {

test::CarStreet& street() {
  static test::CarStreet s = test::make_car_street("suv");
  return s;
}

// Mean IoU over the views where the car shows 500+ px.
double mean_iou(const test::CarStreet& s, const data::TriMesh& world) {
  const auto& t = s.truth.objects.at(0);
  double sum = 0;
  int n = 0;
  for (const auto& v : s.views.views) {
    const auto& tv = s.truth.views.at(v.name);
    bool seen = false;
    for (const auto& o : tv) seen |= o.id == t.id && o.pixels >= 500;
    if (!seen || v.instance.empty()) continue;
    const cv::Mat truth = v.instance == t.id;
    sum += pose_align::mask_iou(pose_align::rasterize(world.vertices, world.faces, v.camera).mask, truth);
    ++n;
  }
  return n ? sum / n : 0.0;
}

mesh_semiconvex::SemiconvexOptions quick_hull() {
  mesh_semiconvex::SemiconvexOptions h;
  h.samples = 8000;
  h.remesh_vertices = 1500;
  h.final_faces = 1500;
  return h;
}

std::vector<pose_align::ViewImage> views_of(const test::CarStreet& s, const MorphOptions& o) {
  std::vector<pose_align::ViewImage> v;
  for (std::size_t i = 0; i < s.scene.cameras.size(); ++i)
    v.push_back(pose_align::prepare_view(s.images[i], s.scene.cameras[i], matching(o)));
  return v;
}

}  // namespace

TEST(Morph, AnotherModelsHullIsPulledOntoTheTrueSilhouettes) {
  const test::CarStreet& s = street();
  const auto& t = s.truth.objects.at(0);
  const data::TriMesh hull = mesh_semiconvex::semiconvex_hull(test::model_mesh(s, "sedan"), quick_hull()).mesh;
  const MorphOptions o;
  const auto images = views_of(s, o);
  std::vector<const pose_align::ViewImage*> views;
  for (const auto& v : images) views.push_back(&v);
  data::TriMesh posed = hull;
  for (auto& v : posed.vertices) v = (t.model_to_world * v.homogeneous()).head<3>();
  const double before = mean_iou(s, posed);
  const MorphResult r = morph_object(hull, t.model_to_world, t.dimensions.x(), views, o);
  ASSERT_TRUE(r.ok) << r.note;
  const double after = mean_iou(s, r.mesh);
  std::cout << "sedan hull on the suv: IoU " << before << " -> " << after << " (" << r.matches << " matches, "
            << r.constrained << " vertices, mean move " << r.mean_move << ", max " << r.max_move << ")\n";
  EXPECT_GT(after, before + 0.02);
  EXPECT_LT(r.max_move, o.max_move * t.dimensions.x() * 2);
  EXPECT_EQ(r.mesh.faces.size(), hull.faces.size());
}

TEST(Morph, WithoutEdgesOrViewsTheHullStaysPosed) {
  const test::CarStreet& s = street();
  const auto& t = s.truth.objects.at(0);
  const data::TriMesh hull = mesh_semiconvex::semiconvex_hull(test::model_mesh(s, "suv"), quick_hull()).mesh;
  MorphResult r = morph_object(hull, t.model_to_world, t.dimensions.x(), {}, MorphOptions{});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("no silhouette point"), std::string::npos) << r.note;
  for (std::size_t i = 0; i < hull.vertices.size(); ++i)
    EXPECT_LT((r.mesh.vertices[i] - (t.model_to_world * hull.vertices[i].homogeneous()).head<3>()).norm(), 1e-9);
  r = morph_object({}, t.model_to_world, t.dimensions.x(), {}, MorphOptions{});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("empty"), std::string::npos);
  r = morph_object(hull, t.model_to_world, 0.0, {}, MorphOptions{});
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("degenerate"), std::string::npos);
}
