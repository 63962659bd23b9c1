#include "sim/scene.h"

#include <gtest/gtest.h>

#include "sim/test_scenes.h"

namespace procamsim {
namespace {

TEST(SceneTest, BoxTrianglesSpanItsExtentsInWorld) {
  const SceneObject b = MakeBox(1, {0.2, 0.4, 0.6}, {1, 2, 3});
  const TriangleMesh m = b.WorldTriangles();
  EXPECT_EQ(m.size(), 12u);
  Eigen::Vector3f lo = m.vertices[0], hi = m.vertices[0];
  for (const auto& v : m.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  EXPECT_NEAR(lo.x(), 0.9, 1e-6);
  EXPECT_NEAR(hi.y(), 2.2, 1e-6);
  EXPECT_NEAR(hi.z() - lo.z(), 0.6, 1e-6);
}

TEST(SceneTest, CylinderVerticesLieOnItsRadius) {
  SceneObject c;
  c.type = ShapeType::kCylinder;
  c.radius_m = 0.015;
  c.height_m = 0.005;
  c.segments = 64;
  const TriangleMesh m = c.WorldTriangles();
  EXPECT_EQ(m.size(), 4u * 64);
  for (size_t i = 2; i < m.vertices.size(); ++i)
    EXPECT_NEAR(m.vertices[i].head<2>().norm(), 0.015, 1e-7);
}

TEST(SceneTest, ValidateNamesTheProblem) {
  Scene s = TableWithClutter();
  EXPECT_EQ(s.Validate(), "");
  s.objects[1].id = 1;
  EXPECT_NE(s.Validate().find("id used twice"), std::string::npos);
  s = TableWithClutter();
  s.objects[2].radius_m = -1;
  EXPECT_NE(s.Validate().find("radius_m"), std::string::npos);
  s = TableWithClutter();
  s.objects[0].material.albedo.x() = 1.5;
  EXPECT_NE(s.Validate().find("albedo"), std::string::npos);
}

TEST(SceneTest, TextureAppliesToTheTopFaceOnly) {
  SceneObject b = MakeBox(1, {0.4, 0.2, 0.1}, {1, 2, 0.05});
  auto tex = std::make_shared<cv::Mat3f>(2, 2, cv::Vec3f(0, 0, 0));
  (*tex)(0, 1) = cv::Vec3f(1, 1, 1);  // top-right quadrant (+x, +y) white
  b.material.texture = tex;
  EXPECT_NEAR(b.AlbedoAt({1.15, 2.08, 0.1}).x(), 1.0, 1e-5);  // +x, +y on top
  EXPECT_NEAR(b.AlbedoAt({0.85, 1.92, 0.1}).x(), 0.0, 1e-5);  // -x, -y on top
  EXPECT_NEAR(b.AlbedoAt({1.0, 2.0, 0.1}).x(), 0.25, 1e-5);   // the centre blends all four
  EXPECT_NEAR(b.AlbedoAt({1.2, 2.0, 0.05}).x(), 0.8, 1e-5);   // a side face keeps the plain albedo
  Scene s;
  s.objects.push_back(b);
  EXPECT_EQ(s.Validate(), "");
  s.objects[0].type = ShapeType::kSphere;
  EXPECT_NE(s.Validate(), "");
}

TEST(SceneTest, TriangleCountSkipsExactSpheres) {
  const Scene s = TableWithClutter();
  EXPECT_EQ(s.TriangleCount(), 12u + 12u + 4u * 128);
}

// A bowed plane (mrcal's two parabolas): its triangles follow PlanePoint,
// flat at the edges, deflected by bx + by at the centre, within the 32 x 32
// tessellation's chord error (bow / 32^2 at most).
TEST(SceneTest, BowedPlaneFollowsItsTwoParabolas) {
  SceneObject p;
  p.type = ShapeType::kPlane;
  p.size_m = {0.4, 0.3, 0};
  p.bow_m = {0.002, 0.001};
  EXPECT_EQ(Scene{{p}}.Validate(), "");
  EXPECT_NEAR(p.PlanePoint(0, 0).z(), 0.003, 1e-15);
  EXPECT_NEAR(p.PlanePoint(0.2, 0.15).z(), 0, 1e-15);
  EXPECT_NEAR(p.PlanePoint(0.1, 0).z(), 0.002 * 0.75 + 0.001, 1e-15);
  const TriangleMesh m = p.WorldTriangles();
  EXPECT_EQ(m.size(), 2u * 32 * 32);
  double worst = 0;
  for (const auto& v : m.vertices)
    worst = std::max(worst, std::abs(v.z() - p.PlanePoint(v.x(), v.y()).z()));
  EXPECT_LT(worst, 1e-7);  // the vertices lie on it (float)
  p.bow_m = {0.1, 0};
  EXPECT_NE(Scene{{p}}.Validate().find("bow"), std::string::npos);
  SceneObject box = p;
  box.type = ShapeType::kBox, box.size_m = {1, 1, 1}, box.bow_m = {0.001, 0};
  EXPECT_NE(Scene{{box}}.Validate().find("only a plane can bow"), std::string::npos);
}

}  // namespace
}  // namespace procamsim
