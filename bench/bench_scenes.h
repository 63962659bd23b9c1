// The benchmark scene: a table with ~50k triangles of clutter.
#pragma once

#include "sim/scene.h"
#include "sim/test_scenes.h"

namespace procamsim {

inline Scene BenchTableScene() {
  Scene s;
  s.objects.push_back(MakeBox(1, {1.6, 1.2, 0.03}, {0, 0, -0.015}));
  int id = 2;
  // 10 tessellated balls (64 x 32 -> 4032 triangles each) and 6 mugs (384 segments):
  // 49.5k triangles.
  for (int i = 0; i < 10; ++i) {
    SceneObject ball;
    ball.type = ShapeType::kSphere;
    ball.radius_m = 0.03 + 0.004 * (i % 4);
    ball.segments = 64;
    SceneObject mesh;
    mesh.id = id++;
    mesh.type = ShapeType::kMesh;
    mesh.mesh = ball.WorldTriangles();
    mesh.world_from_object.translation() =
        Eigen::Vector3d(-0.45 + 0.09 * i, 0.18 * ((i % 3) - 1), ball.radius_m);
    s.objects.push_back(mesh);
  }
  for (int i = 0; i < 6; ++i) {
    SceneObject mug;
    mug.id = id++;
    mug.type = ShapeType::kCylinder;
    mug.radius_m = 0.04;
    mug.height_m = 0.1;
    mug.segments = 384;
    mug.world_from_object.translation() = Eigen::Vector3d(-0.4 + 0.16 * i, -0.3, 0.05);
    s.objects.push_back(mug);
  }
  return s;
}

}  // namespace procamsim
