#include "eval/scenario.h"

#include <cmath>
#include <filesystem>

#include "eval/yaml_reader.h"
#include "sim/gltf_mesh.h"

namespace procamsim {

Rigid3 DepthCameraSpec::WorldFromCamera() const { return WorldFromCameraLookAt(position_m, look_at_m, up_m); }

const std::vector<std::string>& ExperimentNames() {
  static const std::vector<std::string> names = {"depth_accuracy"};
  return names;
}

namespace {

Material ParseMaterial(YamlMap& m) {
  Material mat;
  mat.albedo = m.Vec3("albedo", mat.albedo);
  for (int i = 0; i < 3; ++i)
    if (mat.albedo[i] < 0 || mat.albedo[i] > 1) throw m.Error("albedo", "expected three values in [0, 1]");
  mat.ir_reflectivity = m.DoubleIn("ir_reflectivity", mat.ir_reflectivity, 0, 1);
  return mat;
}

SceneObject ParseObject(YamlMap& m, const std::string& scenario_dir) {
  SceneObject o;
  const std::string type = m.Choice("type", "", {"box", "plane", "cylinder", "disk", "sphere", "mesh"});
  o.id = int(m.IntIn("id", 0, 1, 65535));
  o.world_from_object.linear() = RotationFromEulerXyzDeg(m.Vec3("rotation_deg", Eigen::Vector3d::Zero()));
  o.world_from_object.translation() = m.Vec3("position_m", Eigen::Vector3d::Zero());
  o.material = ParseMaterial(m);
  auto positive = [&](const char* key, double fallback) {
    return m.DoubleIn(key, fallback, 0, 1e6, /*open_lo=*/true);
  };
  if (type == "box") {
    o.type = ShapeType::kBox;
    o.size_m = m.Vec3("size_m");
    if (!(o.size_m.minCoeff() > 0)) throw m.Error("size_m", "expected three positive sizes in metres");
  } else if (type == "plane") {
    o.type = ShapeType::kPlane;
    const std::vector<double> s = m.Doubles("size_m", 2);
    if (s.size() != 2 || !(s[0] > 0 && s[1] > 0)) throw m.Error("size_m", "expected two positive sizes [width, height] in metres");
    o.size_m = {s[0], s[1], 0};
  } else if (type == "cylinder" || type == "disk") {
    o.type = ShapeType::kCylinder;
    o.radius_m = type == "disk" ? positive("diameter_m", 0.03) / 2 : positive("radius_m", 0.05);
    o.height_m = type == "disk" ? positive("thickness_m", 0.005) : positive("height_m", 0.1);
    o.segments = int(m.IntIn("segments", 128, 8, 4096));
  } else if (type == "sphere") {
    o.type = ShapeType::kSphere;
    o.radius_m = positive("radius_m", 0.05);
  } else {
    o.type = ShapeType::kMesh;
    const std::string file = m.String("file");
    const std::filesystem::path path = std::filesystem::path(file).is_absolute()
                                           ? std::filesystem::path(file)
                                           : std::filesystem::path(scenario_dir) / file;
    const double scale = positive("scale", 1.0);
    try {
      o.mesh = LoadGltfMesh(path.string());
    } catch (const AssetError& e) {
      throw m.Error("file", std::string("cannot load mesh: ") + e.what());
    }
    for (auto& v : o.mesh.vertices) v *= float(scale);
  }
  m.ReportUnused();
  return o;
}

DepthCameraSpec ParseDepthCamera(YamlMap& m) {
  DepthCameraSpec spec;
  DepthSensorOptions& s = spec.sensor;
  const std::string model = m.Choice("model", "kinect_v1", {"kinect_v1", "ideal"});
  s.model = model == "ideal" ? DepthModel::kIdeal : DepthModel::kKinectV1;
  const std::string noise = m.Choice("noise", s.model == DepthModel::kIdeal ? "none" : "nguyen2012",
                                     {"none", "nguyen2012", "khoshelham2012"});
  s.axial_noise = noise == "none" ? AxialNoise::kNone : noise == "nguyen2012" ? AxialNoise::kNguyen2012 : AxialNoise::kKhoshelham2012;
  const std::string lateral =
      m.Choice("lateral_noise", s.model == DepthModel::kIdeal ? "none" : "nguyen2012", {"none", "nguyen2012"});
  s.lateral_noise = lateral == "none" ? LateralNoise::kNone : LateralNoise::kNguyen2012;
  if (s.model == DepthModel::kIdeal && (s.axial_noise != AxialNoise::kNone || s.lateral_noise != LateralNoise::kNone))
    throw m.Error(m.Has("noise") ? "noise" : "lateral_noise", "the ideal model has no noise; use model: kinect_v1");
  CameraIntrinsics& k = s.intrinsics;
  k.width = int(m.IntIn("width", 640, 1, 16384));
  k.height = int(m.IntIn("height", 480, 1, 16384));
  k.fx = m.DoubleIn("fx", 580, 0, 1e6, true);
  k.fy = m.DoubleIn("fy", k.fx, 0, 1e6, true);
  k.cx = m.Double("cx", (k.width - 1) / 2.0);
  k.cy = m.Double("cy", (k.height - 1) / 2.0);
  if (m.Has("distortion")) {
    const std::vector<double> d = m.Doubles("distortion", 5);
    if (d.size() != 5) throw m.Error("distortion", "expected five coefficients [k1, k2, p1, p2, k3]");
    k.distortion = {d[0], d[1], d[2], d[3], d[4]};
  }
  s.fps = m.DoubleIn("fps", 30, 0, 1000, true);
  s.emitter_in_camera_m = {m.DoubleIn("baseline_m", 0.075, 0, 1, s.model == DepthModel::kKinectV1), 0, 0};
  s.min_range_m = m.DoubleIn("min_range_m", 0.5, 0, 100);
  s.max_range_m = m.DoubleIn("max_range_m", 4.0, 0, 100, true);
  if (s.max_range_m <= s.min_range_m) throw m.Error("max_range_m", "must be greater than min_range_m");
  s.max_incidence_deg = m.DoubleIn("max_incidence_deg", 80, 0, 90, true);
  s.disparity_step_px = m.DoubleIn("disparity_step_px", 0.125, 0, 1, true);
  s.min_ir_return = m.DoubleIn("min_ir_return", 0.02, 0, 1, false, true);
  spec.position_m = m.Vec3("position_m", spec.position_m);
  spec.look_at_m = m.Vec3("look_at_m", spec.look_at_m);
  spec.up_m = m.Vec3("up_m", spec.up_m);
  if ((spec.position_m - spec.look_at_m).norm() < 1e-6) throw m.Error("look_at_m", "must differ from position_m");
  if (spec.up_m.norm() < 1e-9) throw m.Error("up_m", "must be a non-zero vector");
  const std::string err = s.Validate();
  if (!err.empty()) throw InputError(m.WhereMap(), m.context() + ": " + err);
  m.ReportUnused();
  return spec;
}

DepthAccuracyTrials ParseDepthAccuracy(YamlMap& m, const Scene& world) {
  DepthAccuracyTrials t;
  t.ground_object_id = int(m.IntIn("ground_object_id", 1, 1, 65535));
  bool found = false;
  for (const auto& o : world.objects) found |= o.id == t.ground_object_id;
  if (!found) throw m.Error("ground_object_id", "no object in world.objects has this id");
  t.heights_m = m.Doubles("heights_m");
  for (double h : t.heights_m)
    if (!(h > 0)) throw m.Error("heights_m", "heights must be positive distances in metres");
  t.frames_per_height = int(m.IntIn("frames_per_height", 10, 1, 100000));
  if (m.Has("frontal_plane_distances_m")) {
    t.frontal_plane_distances_m = m.Doubles("frontal_plane_distances_m");
    for (double d : t.frontal_plane_distances_m)
      if (!(d > 0)) throw m.Error("frontal_plane_distances_m", "distances must be positive, in metres");
  }
  t.frames_per_distance = int(m.IntIn("frames_per_distance", 5, 1, 100000));
  if (m.Has("frontal_plane_size_m")) {
    const std::vector<double> s = m.Doubles("frontal_plane_size_m", 2);
    if (s.size() != 2 || !(s[0] > 0 && s[1] > 0)) throw m.Error("frontal_plane_size_m", "expected [width, height] > 0");
    t.frontal_plane_size_m = {s[0], s[1]};
  }
  if (auto mat = m.OptionalMap("frontal_plane_material")) {
    t.frontal_plane_material = ParseMaterial(*mat);
    mat->ReportUnused();
  }
  m.ReportUnused();
  return t;
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  YamlMap root = YamlMap::LoadFile(path);
  Scenario sc;
  sc.file = path;
  sc.name = root.String("name");
  for (char c : sc.name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      throw root.Error("name", "use letters, digits, '_' and '-' only");
  sc.description = root.String("description", "");
  sc.experiment = root.Choice("experiment", "", ExperimentNames());
  sc.seed = uint64_t(root.IntIn("seed", 0, 0, INT64_MAX));
  const std::string dir = std::filesystem::path(path).parent_path().string();

  YamlMap world = root.Map("world");
  for (YamlMap& om : world.MapList("objects")) sc.world.objects.push_back(ParseObject(om, dir));
  world.ReportUnused();
  const std::string werr = sc.world.Validate();
  if (!werr.empty()) throw InputError(world.WhereMap(), "world: " + werr);

  YamlMap rig = root.Map("rig");
  YamlMap cam = rig.Map("depth_camera");
  sc.depth_camera = ParseDepthCamera(cam);
  rig.ReportUnused();

  YamlMap trials = root.Map("trials");
  if (sc.experiment == "depth_accuracy") sc.trials = ParseDepthAccuracy(trials, sc.world);
  root.ReportUnused();
  return sc;
}

}  // namespace procamsim
