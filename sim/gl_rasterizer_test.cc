#include "sim/gl_rasterizer.h"

#include <gtest/gtest.h>

#include "sim/gltf_mesh.h"
#include "sim/raytracer.h"
#include "sim/test_scenes.h"

namespace procamsim {
namespace {

TEST(GlRasterizerTest, AgreesWithEmbreeAwayFromSilhouettes) {
  Scene s = TableWithClutter();
  // A rotated mesh object as well.
  SceneObject mesh;
  mesh.id = 9;
  mesh.type = ShapeType::kMesh;
  mesh.mesh = MakeBox(1, {0.08, 0.05, 0.04}, {0, 0, 0}).WorldTriangles();
  mesh.world_from_object.linear() = RotationFromEulerXyzDeg({10, 20, 35});
  mesh.world_from_object.translation() = Eigen::Vector3d(-0.25, -0.2, 0.05);
  s.objects.push_back(mesh);
  CameraIntrinsics k;
  const Rigid3 pose = WorldFromCameraLookAt({0.1, -0.35, 0.95}, {0, 0, 0});
  const cv::Mat1f gl = RasterizePlanarDepth(s, k, pose);
  const RayTracer tracer(s);
  ThreadPool pool(2);
  HitBuffer hits;
  tracer.CastCamera(CameraRays::For(k), pose, nullptr, pool, &hits);
  int compared = 0, agree = 0, interior_mismatch = 0;
  for (int v = 1; v + 1 < k.height; ++v)
    for (int u = 1; u + 1 < k.width; ++u) {
      const size_t p = size_t(v) * k.width + u;
      bool interior = hits.object_id[p] != 0;
      for (int dv = -1; dv <= 1 && interior; ++dv)
        for (int du = -1; du <= 1 && interior; ++du) {
          const size_t q = size_t(v + dv) * k.width + u + du;
          interior = hits.object_id[q] == hits.object_id[p] &&
                     std::abs(hits.planar_z_m[q] - hits.planar_z_m[p]) < 0.01f;
        }
      if (!interior) continue;
      ++compared;
      if (gl(v, u) == 0) ++interior_mismatch;
      if (std::abs(gl(v, u) - hits.planar_z_m[p]) < 0.5e-3) ++agree;
    }
  EXPECT_GT(compared, 250000);
  EXPECT_GE(double(agree) / compared, 0.995) << agree << " of " << compared;
  EXPECT_EQ(interior_mismatch, 0);
}

TEST(GlRasterizerTest, RejectsDistortion) {
  CameraIntrinsics k;
  k.distortion.k1 = 0.1;
  EXPECT_THROW(RasterizePlanarDepth(TableWithClutter(), k, Rigid3::Identity()),
               std::invalid_argument);
}

}  // namespace
}  // namespace procamsim
