// Small scenes shared by the sim tests and the benchmarks.
#pragma once

#include <vector>

#include "sim/hand.h"
#include "sim/scene.h"

namespace procamsim {

inline SceneObject MakeBox(int id, const Eigen::Vector3d& size, const Eigen::Vector3d& centre) {
  SceneObject o;
  o.id = id;
  o.type = ShapeType::kBox;
  o.size_m = size;
  o.world_from_object.translation() = centre;
  return o;
}

inline SceneObject MakeSphere(int id, double radius, const Eigen::Vector3d& centre) {
  SceneObject o;
  o.id = id;
  o.type = ShapeType::kSphere;
  o.radius_m = radius;
  o.world_from_object.translation() = centre;
  return o;
}

// A 10 x 10 m wall, its face the plane z = 0, for a camera looking along -z.
inline Scene FrontalWall() {
  Scene s;
  s.objects.push_back(MakeBox(1, {10, 10, 0.02}, {0, 0, -0.01}));
  return s;
}

// A 1.2 x 0.8 m table (top at z = 0) with a few objects on it.
inline Scene TableWithClutter() {
  Scene s;
  s.objects.push_back(MakeBox(1, {1.2, 0.8, 0.03}, {0, 0, -0.015}));
  s.objects.push_back(MakeBox(2, {0.10, 0.15, 0.08}, {-0.2, 0.1, 0.04}));
  SceneObject cyl;
  cyl.id = 3;
  cyl.type = ShapeType::kCylinder;
  cyl.radius_m = 0.05;
  cyl.height_m = 0.12;
  cyl.world_from_object.translation() = Eigen::Vector3d(0.15, -0.1, 0.06);
  s.objects.push_back(cyl);
  s.objects.push_back(MakeSphere(4, 0.06, {0.1, 0.15, 0.06}));
  return s;
}

// A pointing hand over the table, for the fixed + moving capture.
inline Scene HandOver(const Eigen::Vector3d& at) {
  Scene s;
  HandOptions ho;
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = Eigen::AngleAxisd(-0.8, Eigen::Vector3d::UnitX()).toRotationMatrix();
  pose.translation() = at;
  Material skin;
  skin.ir_reflectivity = 0.6;
  s.objects.push_back(
      HandObject(9, ho, PoseHand(ho, HandJoints::Of(HandPose::kPoint)), pose, skin));
  return s;
}

// The two places the fixed + moving capture tests put HandOver's hand, and
// the union of a scene with that hand.
inline const std::vector<Eigen::Vector3d>& HandPlaces() {
  static const std::vector<Eigen::Vector3d> at{{-0.1, -0.15, 0.25}, {0.12, 0.05, 0.15}};
  return at;
}
inline Scene WithObjectsOf(Scene s, const Scene& more) {
  s.objects.insert(s.objects.end(), more.objects.begin(), more.objects.end());
  return s;
}

}  // namespace procamsim
