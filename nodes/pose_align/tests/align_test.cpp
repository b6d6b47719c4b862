// The alignment on rendered views with known answers: procedural cars of the
// database parked in a street (ibr.scene.assets, simulated MVS points), the
// true pose perturbed by 10 deg and 10 % of the car length, aligned back;
// and the inputs it must survive (no mesh, no views, no edges, one view, a
// car 100 m away) keep their pose or stay finite.
#include "ibrflow/cad_retrieve/retrieve.h"
#include "ibrflow/pose_align/align.h"
#include "ibrflow_test/car_street.h"

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include <iostream>

using namespace ibrflow;
using namespace ibrflow::pose_align;

namespace {

using Street = test::CarStreet;

Street& street() {
  static Street s = test::make_car_street();
  return s;
}

double model_length(const Street& s, const std::string& name) {
  return s.db.models[static_cast<std::size_t>(test::model_index(s, name))].dimensions.x();
}

// A similarity's rotation and scale.
double scale_of(const Eigen::Matrix4d& T) { return std::cbrt(T.topLeftCorner<3, 3>().determinant()); }
Eigen::Matrix3d rotation_of(const Eigen::Matrix4d& T) { return T.topLeftCorner<3, 3>() / scale_of(T); }

// The pose turned by `deg` about `up` through its origin and moved by `shift`.
Eigen::Matrix4d perturbed(const Eigen::Matrix4d& T, const Eigen::Vector3d& up, double deg,
                          const Eigen::Vector3d& shift) {
  Eigen::Matrix4d P = Eigen::Matrix4d::Identity();
  const Eigen::Vector3d o = T.topRightCorner<3, 1>();
  const Eigen::Matrix3d R = Eigen::AngleAxisd(deg * M_PI / 180, up.normalized()).toRotationMatrix();
  P.topLeftCorner<3, 3>() = R;
  P.topRightCorner<3, 1>() = o + shift - R * o;
  return P * T;
}

struct ViewSet {
  std::vector<ViewImage> images;
  std::vector<Eigen::Vector3d> points;
};

ViewSet views_of(const Street& s, const AlignOptions& o, long min_pixels = 500) {
  ViewSet st;
  const auto& t = s.truth.objects.at(0);
  const Eigen::Vector3d centre = t.model_to_world.topRightCorner<3, 1>();
  for (std::size_t i = 0; i < s.scene.cameras.size(); ++i) {
    const auto& tv = s.truth.views.at(s.scene.cameras[i].name);
    bool seen = false;
    for (const auto& v : tv) seen |= v.id == t.id && v.pixels >= min_pixels;
    if (seen) st.images.push_back(prepare_view(s.images[i], s.scene.cameras[i], o));
  }
  for (const auto& p : s.scene.points)
    if ((p.X - centre).norm() < t.dimensions.x()) st.points.push_back(p.X);
  return st;
}

std::vector<const ViewImage*> pointers(const ViewSet& st) {
  std::vector<const ViewImage*> v;
  for (const auto& im : st.images) v.push_back(&im);
  return v;
}

// Each matching filter on its own still brings a pose 10 deg and 10 % of
// the car length off back within 2 deg and 2 %.
void expect_converges(const AlignOptions& o, const std::string& what) {
  const Street& s = street();
  ASSERT_EQ(s.truth.objects.size(), 1u);
  const auto& t = s.truth.objects[0];
  const data::TriMesh mesh = model_mesh(s, t.name);
  const double length = model_length(s, t.name);
  const ViewSet st = views_of(s, o);
  ASSERT_GE(st.images.size(), 4u);
  const Eigen::Vector3d up = cad_retrieve::scene_up(s.scene);
  Eigen::Vector3d e1, e2;
  cad_retrieve::ground_basis(up, e1, e2);
  for (const double sign : {1.0, -1.0}) {
    const Eigen::Vector3d shift = sign * 0.1 * t.dimensions.x() * (e1 + e2).normalized();
    const Eigen::Matrix4d start = perturbed(t.model_to_world, up, sign * 10, shift);
    const AlignResult r = align_object(mesh, length, start, pointers(st), st.points, o);
    ASSERT_TRUE(r.ok) << r.note;
    const double rot = rotation_deg(rotation_of(r.model_to_world) * rotation_of(t.model_to_world).transpose());
    const double trans =
        (r.model_to_world.topRightCorner<3, 1>() - t.model_to_world.topRightCorner<3, 1>()).norm() / t.dimensions.x();
    const double sc = scale_of(r.model_to_world) / scale_of(t.model_to_world) - 1;
    std::cout << what << ", perturbed " << sign * 10 << " deg: " << r.rounds << " rounds, " << r.matches
              << " edge matches, " << r.pairs_3d << " 3D pairs, edge rms " << r.edge_rms_px << " px; rotation error "
              << rot << " deg, translation " << 100 * trans << " %, scale " << 100 * sc << " %\n";
    EXPECT_LE(rot, 2.0) << what;
    EXPECT_LE(trans, 0.02) << what;
    EXPECT_LE(std::abs(sc), 0.02) << what;
    EXPECT_NEAR(r.rotated_deg, 10.0, 2.0) << what;
  }
}

}  // namespace

TEST(Align, APerturbedPoseConvergesBackToTheTruth) { expect_converges(AlignOptions{}, "defaults"); }

TEST(Align, WithTheColourFilterAPerturbedPoseConvergesBack) {
  AlignOptions o;
  o.colour_filter = true;
  o.vote = false;
  expect_converges(o, "colour filter");
}

TEST(Align, WithTheMultiViewVoteAPerturbedPoseConvergesBack) {
  AlignOptions o;
  o.colour_filter = false;
  o.vote = true;
  expect_converges(o, "vote");
}

TEST(Align, EdgesAloneBringTheSilhouetteBack) {
  // No MVS points: the silhouettes must carry the alignment.
  const Street& s = street();
  const auto& t = s.truth.objects[0];
  const AlignOptions o;
  const ViewSet st = views_of(s, o);
  const Eigen::Vector3d up = cad_retrieve::scene_up(s.scene);
  Eigen::Vector3d e1, e2;
  cad_retrieve::ground_basis(up, e1, e2);
  const Eigen::Matrix4d start = perturbed(t.model_to_world, up, 5, 0.05 * t.dimensions.x() * e1);
  const AlignResult r = align_object(model_mesh(s, t.name), model_length(s, t.name), start, pointers(st), {}, o);
  ASSERT_TRUE(r.ok) << r.note;
  EXPECT_EQ(r.pairs_3d, 0);
  const double before =
      (start.topRightCorner<3, 1>() - t.model_to_world.topRightCorner<3, 1>()).norm() / t.dimensions.x();
  const double after =
      (r.model_to_world.topRightCorner<3, 1>() - t.model_to_world.topRightCorner<3, 1>()).norm() / t.dimensions.x();
  std::cout << "edges only: translation error " << 100 * before << " % -> " << 100 * after << " %\n";
  EXPECT_LT(after, 0.5 * before);
}

TEST(Align, InputsWithoutAnswerKeepTheirPose) {
  const Street& s = street();
  const auto& t = s.truth.objects[0];
  const AlignOptions o;
  const ViewSet st = views_of(s, o);
  const data::TriMesh mesh = model_mesh(s, t.name);
  const double length = model_length(s, t.name);
  // No mesh.
  AlignResult r = align_object({}, length, t.model_to_world, pointers(st), st.points, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("empty"), std::string::npos);
  EXPECT_TRUE(r.model_to_world.isApprox(t.model_to_world));
  // No views, no points.
  r = align_object(mesh, length, t.model_to_world, {}, {}, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("min_matches"), std::string::npos) << r.note;
  EXPECT_TRUE(r.model_to_world.isApprox(t.model_to_world));
  // Flat images: no edges.
  std::vector<ViewImage> flat;
  for (const auto& im : st.images) {
    ViewImage f = im;
    f.bgr.setTo(cv::Scalar(90, 90, 90));
    f.edges.setTo(0);
    f.gx.setTo(0);
    f.gy.setTo(0);
    flat.push_back(f);
  }
  std::vector<const ViewImage*> fp;
  for (const auto& f : flat) fp.push_back(&f);
  r = align_object(mesh, length, t.model_to_world, fp, {}, o);
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(r.model_to_world.isApprox(t.model_to_world));
  // A degenerate pose (zero scale).
  Eigen::Matrix4d zero = t.model_to_world;
  zero.topLeftCorner<3, 3>().setZero();
  r = align_object(mesh, length, zero, pointers(st), st.points, o);
  EXPECT_FALSE(r.ok);
  EXPECT_NE(r.note.find("degenerate"), std::string::npos);
}

TEST(Align, OneViewOrAFarCarStaysFinite) {
  const Street& s = street();
  const auto& t = s.truth.objects[0];
  const AlignOptions o;
  const ViewSet st = views_of(s, o);
  const data::TriMesh mesh = model_mesh(s, t.name);
  const double length = model_length(s, t.name);
  const AlignResult one = align_object(mesh, length, t.model_to_world, {&st.images.front()}, st.points, o);
  EXPECT_TRUE(one.model_to_world.allFinite());
  EXPECT_LE(one.rotated_deg, o.max_step_deg * o.rounds);
  // 100 m down the look direction: a few pixels in every view.
  Eigen::Matrix4d far = t.model_to_world;
  const data::Camera& c0 = s.scene.cameras.front();
  far.topRightCorner<3, 1>() += 100 * c0.R.row(2).transpose();
  const AlignResult r = align_object(mesh, length, far, pointers(st), st.points, o);
  EXPECT_TRUE(r.model_to_world.allFinite());
  if (!r.ok) {
    EXPECT_TRUE(r.model_to_world.isApprox(far));
  }
}
