#include "eval/scenario.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <stb_image.h>

#include "eval/metrics.h"
#include "eval/quiet.h"
#include "eval/registry.h"
#include "eval/scenario_parse.h"
#include "eval/yaml_reader.h"
#include "sim/gltf_mesh.h"
#include "sim/hand.h"
#include "sim/depth_models.h"
#include "sim/texture.h"

namespace procamsim {

double Distribution::Sample(Rng& rng) const {
  switch (kind) {
    case kFixed:
      return a;
    case kUniform:
      return rng.Uniform(a, b);
    case kNormal:
      return std::clamp(rng.Normal(a, b), lo, hi);
  }
  return a;
}

std::filesystem::path ResolvePath(const std::string& scenario_dir, const std::string& file) {
  return std::filesystem::path(file).is_absolute() ? std::filesystem::path(file)
                                                   : std::filesystem::path(scenario_dir) / file;
}

Eigen::Vector3d WorldVec3(YamlMap& m, const std::string& key, const Eigen::Vector3d& fallback) {
  const Eigen::Vector3d v = m.Vec3(key, fallback);
  if (v.cwiseAbs().maxCoeff() > kMaxWorldM)
    throw m.Error(key, "expected coordinates within +-1000 m");
  return v;
}

Eigen::Vector3d ParseAlbedo(YamlMap& m, const std::string& key, const Eigen::Vector3d& fallback) {
  if (!m.Has(key)) return fallback;
  const std::vector<double> a = m.Doubles(key, 3);
  if (a.size() != 3) throw m.Error(key, "a linear RGB triple [r, g, b]");
  for (double x : a)
    if (!(x >= 0 && x <= 1)) throw m.Error(key, "albedos are in [0, 1]");
  return {a[0], a[1], a[2]};
}

Material ParseMaterial(YamlMap& m) {
  Material mat;
  mat.albedo = m.Vec3("albedo", mat.albedo);
  for (int i = 0; i < 3; ++i)
    if (mat.albedo[i] < 0 || mat.albedo[i] > 1)
      throw m.Error("albedo", "expected three values in [0, 1]");
  mat.ir_reflectivity = m.DoubleIn("ir_reflectivity", mat.ir_reflectivity, 0, 1);
  mat.specular = m.DoubleIn("specular", mat.specular, 0, 1);
  mat.shininess = m.DoubleIn("shininess", mat.shininess, 1, 10000);
  return mat;
}

Eigen::Vector3d SunDirection(double elevation_deg, double azimuth_deg) {
  const double el = elevation_deg * M_PI / 180, az = azimuth_deg * M_PI / 180;
  return {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
}

namespace {

// world.sun: illuminance_lux (on a surface facing the sun), elevation_deg,
// azimuth_deg (of the direction toward the sun, from world +x toward +y), and
// an optional window {centre_m, facing_deg (its normal into the room), width_m, height_m}.
SunLight ParseSun(YamlMap& m) {
  SunLight sun;
  sun.illuminance_lux = m.DoubleIn("illuminance_lux", 70000, 0, 200000);
  sun.to_sun = SunDirection(m.DoubleIn("elevation_deg", 35, 0.5, 90),
                            m.DoubleIn("azimuth_deg", 0, -360, 360));
  if (auto w = m.OptionalMap("window")) {
    sun.window = true;
    sun.window_centre_m = WorldVec3(*w, "centre_m", Eigen::Vector3d::Zero());
    const double f = w->DoubleIn("facing_deg", 0, -360, 360) * M_PI / 180;
    sun.window_normal = Eigen::Vector3d(std::cos(f), std::sin(f), 0);
    sun.window_width_m = w->DoubleIn("width_m", 1.2, 0.01, 1000);
    sun.window_height_m = w->DoubleIn("height_m", 1.2, 0.01, 1000);
    w->ReportUnused();
    if (!(sun.to_sun.dot(sun.window_normal) < 0))
      throw m.Error("window",
                    "the sun (azimuth_deg, elevation_deg) is behind this window's wall: "
                    "it cannot shine in through it");
  }
  m.ReportUnused();
  return sun;
}

}  // namespace

void Finish(YamlMap& m, const std::string& validation) {
  if (!validation.empty()) {
    // A message that starts with a key of the map ("near_mm must be ...") points at that key.
    for (const std::string& key : m.Keys())
      if (validation.rfind(key + " ", 0) == 0)
        throw m.Error(key, validation.substr(key.size() + 1));
    throw InputError(m.WhereMap(), m.context() + ": " + validation);
  }
  m.ReportUnused();
}

// The same for a key whose values must lie in [lo, hi].
Distribution ParseDistribution(YamlMap& parent, const std::string& key, Distribution fallback,
                               double lo, double hi) {
  Distribution d = ParseDistribution(parent, key, fallback);
  d.lo = lo, d.hi = hi;
  auto in = [&](double v) { return v >= lo && v <= hi; };
  // Fixed value, uniform bounds, normal mean.
  if (!in(d.a) || (d.kind == Distribution::kUniform && !in(d.b))) {
    char range[96];
    std::snprintf(range, sizeof range, "[%g, %g]", lo, hi);
    throw parent.Error(
        key, std::string("expected values in ") + range +
                 (d.kind == Distribution::kNormal ? " (the normal's mean; draws are clipped to it)"
                                                  : ""));
  }
  return d;
}

Distribution ParseDistribution(YamlMap& parent, const std::string& key, Distribution fallback) {
  if (!parent.Has(key)) return fallback;
  if (auto sub = parent.OptionalMapIfMap(key)) {
    Distribution d;
    if (sub->Has("uniform")) {
      const std::vector<double> r = sub->Doubles("uniform", 2);
      if (r.size() != 2 || !(r[0] <= r[1]))
        throw sub->Error("uniform", "expected [low, high] with low <= high");
      d = {Distribution::kUniform, r[0], r[1]};
    } else if (auto n = sub->OptionalMap("normal")) {
      d = {Distribution::kNormal, n->Double("mean"), n->DoubleIn("std", 0, 0, 1e9)};
      if (!n->Has("std")) throw n->Error("std", "a normal needs its std (missing)");
      n->ReportUnused();
    } else {
      throw parent.Error(
          key, "expected a number, {uniform: [low, high]} or {normal: {mean: m, std: s}}");
    }
    sub->ReportUnused();
    return d;
  }
  return Distribution::Fixed(parent.Double(key));
}

std::string ParseAmbient(YamlMap& m, const std::string& key, const std::string& fallback) {
  return m.Choice(key, fallback, AmbientNames());
}

int ParseSurfaceId(YamlMap& m, const Scene& world, const std::string& key) {
  const int id = int(m.IntIn(key, 1, 1, kMaxUserObjectId));
  for (const auto& o : world.objects)
    if (o.id == id) return id;
  throw m.Error(key, "no object in world.objects has this id");
}

void CheckDistinctTags(YamlMap& m, const std::string& key, const std::vector<double>& values,
                       const std::string& unit) {
  std::map<std::string, double> seen;
  for (double v : values) {
    const std::string tag = ValueTag(v, unit);
    const auto [it, fresh] = seen.emplace(tag, v);
    if (!fresh) {
      std::ostringstream msg;
      msg << "values " << it->second << " and " << v << " would both name metrics '..._" << tag
          << "': give each value once";
      throw m.Error(key, msg.str());
    }
  }
}

void ParseGrid(YamlMap& m, int* cols, int* rows) {
  if (!m.Has("grid")) return;
  const std::vector<double> g = m.Doubles("grid", 2);
  if (g.size() != 2 || g[0] < 1 || g[1] < 1 || g[0] > 1000 || g[1] > 1000 ||
      g[0] != std::floor(g[0]) || g[1] != std::floor(g[1]))
    throw m.Error("grid", "expected [columns, rows], whole numbers in [1, 1000]");
  *cols = int(g[0]), *rows = int(g[1]);
}

namespace {

// An 8-bit PNG / JPEG texture, its size checked from the header before decoding.
cv::Mat ReadTexture(YamlMap& m, const std::filesystem::path& path, size_t* texels_left) {
  constexpr int kMaxTextureSide = 8192;
  const std::string what =
      "cannot read image " + path.string() + " (expected an 8-bit PNG or JPEG)";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec))
    throw m.Error("texture", "no such file: " + path.string() +
                                 " (relative names are taken from the scenario's directory)");
  if (!std::filesystem::is_regular_file(path, ec))
    throw m.Error("texture", path.string() + " is not a file (expected an 8-bit PNG or JPEG)");
  int w = 0, h = 0, comp = 0;
  if (!stbi_info(path.string().c_str(), &w, &h, &comp)) throw m.Error("texture", what);
  if (w <= 0 || h <= 0 || w > kMaxTextureSide || h > kMaxTextureSide)
    throw m.Error("texture", path.string() + " is " + std::to_string(w) + "x" + std::to_string(h) +
                                 " pixels; textures are limited to 8192x8192");
  if (size_t(w) * size_t(h) > *texels_left)
    throw m.Error(
        "texture",
        "the world's textures would hold more than 8192 x 8192 texels together (~800 MB)");
  *texels_left -= size_t(w) * size_t(h);
  const cv::Mat img = QuietImread(path.string());
  if (img.empty()) throw m.Error("texture", what);
  return img;
}

SceneObject ParseObject(YamlMap& m, const std::string& scenario_dir,
                        std::vector<std::string>* inputs, size_t* texels_left) {
  SceneObject o;
  const std::string type =
      m.Choice("type", "", {"box", "plane", "cylinder", "disk", "sphere", "mesh"});
  o.id = int(m.IntIn("id", 0, 1, kMaxUserObjectId));  // the ids above are the experiments' own
  o.world_from_object.linear() =
      RotationFromEulerXyzDeg(m.Vec3("rotation_deg", Eigen::Vector3d::Zero()));
  o.world_from_object.translation() = WorldVec3(m, "position_m", Eigen::Vector3d::Zero());
  o.material = ParseMaterial(m);
  if (m.Has("texture")) {
    if (type != "plane" && type != "box")
      throw m.Error("texture", "only planes and boxes (their top face) take a texture");
    const std::string file = m.String("texture");
    const std::filesystem::path path = ResolvePath(scenario_dir, file);
    inputs->push_back(path.string());
    const cv::Mat img = ReadTexture(m, path, texels_left);
    // 8-bit sRGB (BGR) -> linear RGB reflectance.
    auto tex = std::make_shared<cv::Mat3f>(LinearTextureFromSrgb(img));
    o.material.texture = tex;
  }
  auto positive = [&](const char* key, double fallback) {
    return m.DoubleIn(key, fallback, 0, kMaxWorldM, /*open_lo=*/true);
  };
  if (type == "box") {
    o.type = ShapeType::kBox;
    o.size_m = m.Vec3("size_m");
    if (!(o.size_m.minCoeff() > 0 && o.size_m.maxCoeff() <= kMaxWorldM))
      throw m.Error("size_m", "expected three positive sizes in metres, at most 1000");
  } else if (type == "plane") {
    o.type = ShapeType::kPlane;
    const std::vector<double> s = m.Doubles("size_m", 2);
    if (s.size() != 2 || !(s[0] > 0 && s[1] > 0 && s[0] <= kMaxWorldM && s[1] <= kMaxWorldM))
      throw m.Error("size_m",
                    "expected two positive sizes [width, height] in metres, at most 1000");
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
    const std::filesystem::path path = ResolvePath(scenario_dir, file);
    inputs->push_back(path.string());
    const double scale = positive("scale", 1.0);
    try {
      o.mesh = LoadGltfMesh(path.string(), kMaxGltfTriangles, inputs);  // (+ its buffers)
    } catch (const AssetError& e) {
      throw m.Error("file", std::string("cannot load mesh: ") + e.what());
    }
    for (auto& v : o.mesh.vertices) {
      v *= float(scale);
      if (!(v.cwiseAbs().maxCoeff() <= kMaxWorldM))
        throw m.Error("file", path.string() + ": a vertex (times scale) lies beyond +-1000 m");
    }
  }
  m.ReportUnused();
  return o;
}

// width, height, fx, fy, cx, cy, distortion, thin_prism: defaults from `k`. The field of
// view stays below ~175 deg, the principal point within an image's size of the
// image, the lens within what real lenses (and the undistortion) handle.
CameraIntrinsics ParseIntrinsics(YamlMap& m, CameraIntrinsics k) {
  k.width = int(m.IntIn("width", k.width, 1, 16384));
  k.height = int(m.IntIn("height", k.height, 1, 16384));
  const double min_f = 0.025 * std::max(k.width, k.height);
  k.fx = m.DoubleIn("fx", k.fx, min_f, 1e6);
  k.fy = m.DoubleIn("fy", k.fx, min_f, 1e6);
  k.cx = m.DoubleIn("cx", (k.width - 1) / 2.0, -k.width, 2.0 * k.width);
  k.cy = m.DoubleIn("cy", (k.height - 1) / 2.0, -k.height, 2.0 * k.height);
  if (m.Has("distortion")) {
    const std::vector<double> d = m.Doubles("distortion", 5);
    if (d.size() != 5)
      throw m.Error("distortion", "expected five coefficients [k1, k2, p1, p2, k3]");
    for (int i : {0, 1, 4})
      if (std::abs(d[i]) > 100)
        throw m.Error("distortion", "radial coefficients k1, k2, k3 must be within +-100");
    for (int i : {2, 3})
      if (std::abs(d[i]) > 1)
        throw m.Error("distortion", "tangential coefficients p1, p2 must be within +-1");
    k.distortion = {d[0], d[1], d[2], d[3], d[4]};
  }
  // OpenCV's thin-prism terms, which the usual five-coefficient calibration lacks.
  if (m.Has("thin_prism")) {
    const std::vector<double> s = m.Doubles("thin_prism", 4);
    if (s.size() != 4) throw m.Error("thin_prism", "expected four coefficients [s1, s2, s3, s4]");
    for (double v : s)
      if (std::abs(v) > 1)
        throw m.Error("thin_prism", "thin-prism coefficients s1..s4 must be within +-1");
    k.distortion.s1 = s[0], k.distortion.s2 = s[1], k.distortion.s3 = s[2], k.distortion.s4 = s[3];
  }
  Eigen::Vector2d bad;
  if (!k.InvertibleOverImage(&bad)) {
    std::ostringstream e;
    e << "this lens cannot be undistorted over the image (pixel (" << bad.x() << ", " << bad.y()
      << ") does not come back): its coefficients are too strong for a real lens";
    throw m.Error(m.Has("thin_prism") ? "thin_prism" : "distortion", e.str());
  }
  return k;
}

// A sensor's frame buffers (bytes per pixel measured on this build: ~49 for a
// depth frame, ~104 for an RGB frame) must fit the memory budget.
void CheckFrameMemory(YamlMap& m, const CameraIntrinsics& k, double bytes_per_pixel) {
  constexpr double kBudgetBytes = 4.0 * (1ull << 30);
  const double need = double(k.width) * k.height * bytes_per_pixel;
  if (need > kBudgetBytes) {
    char msg[200];
    std::snprintf(
        msg, sizeof msg,
        "%d x %d pixels need about %.1f GiB per frame, over the 4 GiB budget per sensor frame",
        k.width, k.height, need / (1ull << 30));
    throw m.Error(m.Has("width") ? "width" : "height", msg);
  }
}

void ParsePlacement(YamlMap& m, SensorPlacement* p) {
  p->position_m = WorldVec3(m, "position_m", p->position_m);
  p->look_at_m = WorldVec3(m, "look_at_m", p->look_at_m);
  p->up_m = m.Vec3("up_m", p->up_m);
  const Eigen::Vector3d view = p->look_at_m - p->position_m;
  if (view.norm() < 1e-6) throw m.Error("look_at_m", "must differ from position_m");
  if (p->up_m.norm() < 1e-9) throw m.Error("up_m", "must be a non-zero vector");
  if (view.normalized().cross(p->up_m.normalized()).norm() < 1e-6)
    throw m.Error("up_m",
                  "is parallel to the viewing direction (look_at_m - position_m): the image's up "
                  "is undefined");
}

DepthCameraSpec ParseDepthCamera(YamlMap& m) {
  DepthCameraSpec spec;
  DepthSensorOptions& s = spec.sensor;
  std::vector<std::string> models;
  for (const DepthModelInfo& info : DepthModels()) models.push_back(info.name);
  s.model = m.Choice("model", s.model, models);
  s.intrinsics = ParseIntrinsics(m, s.intrinsics);
  CheckFrameMemory(m, s.intrinsics, 64);
  s.fps = m.DoubleIn("fps", s.fps, 0.1, 1000);
  // Which keys each model reads; the others are refused by name.
  const bool ideal = s.model == "ideal", speckle = s.model == "kinect_v1_speckle";
  auto refuse = [&](std::initializer_list<const char*> keys, const std::string& why) {
    for (const char* key : keys)
      if (m.Has(key)) throw m.Error(key, why);
  };
  if (ideal) {
    refuse({"noise", "lateral_noise"}, "the ideal model has no noise; use model: kinect_v1");
    refuse({"baseline_m", "min_range_m", "max_range_m", "max_incidence_deg", "disparity_step_px",
            "min_ir_return", "lateral_correlation_px", "noise_field", "axial_correlation_px",
            "temporal_persistence", "window_px", "window_mix_px", "thin_valid_floor"},
           "the ideal model has no structured-light options; use model: kinect_v1");
    refuse({"speckle"},
           "the ideal model has no dot pattern; speckle options belong to model: "
           "kinect_v1_speckle");
  } else if (speckle) {
    refuse({"noise", "lateral_noise", "max_incidence_deg", "min_ir_return",
            "lateral_correlation_px", "noise_field", "axial_correlation_px",
            "temporal_persistence", "window_px", "window_mix_px", "thin_valid_floor"},
           "kinect_v1_speckle computes its noise, lateral error, incidence and IR limits from the "
           "pattern and the matching; this option belongs to model: kinect_v1");
  } else {
    refuse({"speckle"}, "speckle options belong to model: kinect_v1_speckle");
  }
  if (!ideal) {
    s.emitter_in_camera_m = {m.DoubleIn("baseline_m", s.emitter_in_camera_m.x(), 0, 1, true), 0, 0};
    s.min_range_m = m.DoubleIn("min_range_m", s.min_range_m, 0, 100);
    s.max_range_m = m.DoubleIn("max_range_m", s.max_range_m, 0, 100, true);
    if (s.max_range_m <= s.min_range_m)
      throw m.Error("max_range_m", "must be greater than min_range_m");
    s.disparity_step_px = m.DoubleIn("disparity_step_px", s.disparity_step_px, 0, 1, true);
  }
  if (!ideal && !speckle) {
    const auto axial = m.Choice("noise", "nguyen2012", {"none", "nguyen2012", "khoshelham2012"});
    s.axial_noise = axial == "none"         ? AxialNoise::kNone
                    : axial == "nguyen2012" ? AxialNoise::kNguyen2012
                                            : AxialNoise::kKhoshelham2012;
    s.lateral_noise = m.Choice("lateral_noise", "nguyen2012", {"none", "nguyen2012"}) == "none"
                          ? LateralNoise::kNone
                          : LateralNoise::kNguyen2012;
    s.max_incidence_deg = m.DoubleIn("max_incidence_deg", s.max_incidence_deg, 0, 90, true);
    s.min_ir_return = m.DoubleIn("min_ir_return", s.min_ir_return, 0, 1, false, true);
    s.lateral_correlation_px =
        int(m.IntIn("lateral_correlation_px", s.lateral_correlation_px, 1, 256));
    s.noise_field =
        m.Choice("noise_field", s.noise_field == NoiseField::kWhite ? "white" : "matcher",
                 {"white", "matcher"}) == "white"
            ? NoiseField::kWhite
            : NoiseField::kMatcher;
    const bool white = s.noise_field == NoiseField::kWhite;
    if (white)
      refuse({"axial_correlation_px", "temporal_persistence", "window_px", "window_mix_px",
              "thin_valid_floor"},
             "this option belongs to noise_field: matcher");
    s.axial_correlation_px = int(m.IntIn("axial_correlation_px", s.axial_correlation_px, 1, 256));
    s.temporal_persistence =
        m.DoubleIn("temporal_persistence", s.temporal_persistence, 0, 1);
    s.window_px = int(m.IntIn("window_px", s.window_px, 3, 31));
    s.window_mix_px = m.DoubleIn("window_mix_px", s.window_mix_px, 0, 16);
    s.thin_valid_floor = m.DoubleIn("thin_valid_floor", s.thin_valid_floor, 0, 1);
  }
  if (speckle)
    if (auto k = m.OptionalMap("speckle")) {
      SpeckleOptions& o = s.speckle;
      o.grid_cols = int(k->IntIn("grid_cols", o.grid_cols, 16, 8192));
      o.grid_rows = int(k->IntIn("grid_rows", o.grid_rows, 16, 8192));
      o.tiles_x = int(k->IntIn("tiles_x", o.tiles_x, 1, 64));
      o.tiles_y = int(k->IntIn("tiles_y", o.tiles_y, 1, 64));
      o.dot_fraction = k->DoubleIn("dot_fraction", o.dot_fraction, 0, 1, true);
      o.dot_sigma_cells = k->DoubleIn("dot_sigma_cells", o.dot_sigma_cells, 0.01, 4, true);
      o.center_dot_gain = k->DoubleIn("center_dot_gain", o.center_dot_gain, 0, 100);
      o.tile_falloff = k->DoubleIn("tile_falloff", o.tile_falloff, 0, 1, false, true);
      o.fov_deg = k->DoubleIn("fov_deg", o.fov_deg, 10, 170);
      o.seed = int(k->IntIn("seed", o.seed, 0, 2147483647));
      o.full_well_e = k->DoubleIn("full_well_e", o.full_well_e, 100, 1e7);
      o.read_noise_e = k->DoubleIn("read_noise_e", o.read_noise_e, 0, 1e4);
      o.signal_e_at_1m = k->DoubleIn("signal_e_at_1m", o.signal_e_at_1m, 0, 1e8, true);
      o.ambient_e = k->DoubleIn("ambient_e", o.ambient_e, 0, 1e8);
      o.blur_px = k->DoubleIn("blur_px", o.blur_px, 0, 10);
      o.reference_distance_m = k->DoubleIn("reference_distance_m", o.reference_distance_m, 0.2, 20);
      o.window_px = int(k->IntIn("window_px", o.window_px, 5, 31));
      o.texture_threshold = int(k->IntIn("texture_threshold", o.texture_threshold, 0, 10000));
      o.uniqueness_ratio = int(k->IntIn("uniqueness_ratio", o.uniqueness_ratio, 0, 100));
      o.consistency_px = int(k->IntIn("consistency_px", o.consistency_px, -1, 64));
      o.speckle_window_px = int(k->IntIn("speckle_window_px", o.speckle_window_px, 0, 100000));
      o.speckle_range_px = int(k->IntIn("speckle_range_px", o.speckle_range_px, 1, 64));
      Finish(*k, o.Validate());
    }
  ParsePlacement(m, &spec);
  Finish(m, s.Validate());
  return spec;
}

ProjectorSpec ParseProjector(YamlMap& m) {
  ProjectorSpec spec;
  ProjectorOptions& o = spec.options;
  o.intrinsics = ParseIntrinsics(m, o.intrinsics);
  CheckFrameMemory(m, o.intrinsics, 64);
  o.brightness_lm = m.DoubleIn("brightness_lm", o.brightness_lm, 0, 1e6, true);
  o.black_level = m.DoubleIn("black_level", o.black_level, 0, 1, false, true);
  o.gamma = m.DoubleIn("gamma", o.gamma, 0, 10, true, true);
  o.refresh_hz = m.DoubleIn("refresh_hz", o.refresh_hz, 1, 1000, false, true);
  o.input_lag_ms = m.DoubleIn("input_lag_ms", o.input_lag_ms, 0, 1000);
  o.scanout = m.Choice("scanout", "global", {"global", "progressive"}) == "global"
                  ? ProjectorOptions::Scanout::kGlobal
                  : ProjectorOptions::Scanout::kProgressive;
  o.aperture_mm = m.DoubleIn("aperture_mm", o.aperture_mm, 0, 500);
  const bool focus_given = m.Has("focus_m");
  o.focus_m = m.DoubleIn("focus_m", o.focus_m, 0, 1e4);
  o.lens_samples_per_axis =
      int(m.IntIn("lens_samples_per_axis", o.lens_samples_per_axis, 1, 8));
  ParsePlacement(m, &spec);
  // Focused on the point it looks at, as one sets up a projector, unless told.
  if (!focus_given) {
    o.focus_m = (spec.look_at_m - spec.position_m).norm();
    if (!(o.focus_m >= 0.01 && o.focus_m <= 1e4))
      throw m.Error("look_at_m", "the projector is focused on look_at_m by default, " +
                                     std::to_string(o.focus_m) +
                                     " m away, outside [0.01, 1e4] m: set focus_m");
  }
  Finish(m, o.Validate());
  return spec;
}

RgbCameraSpec ParseRgbCamera(YamlMap& m) {
  RgbCameraSpec spec;
  RgbCameraOptions& o = spec.options;
  o.intrinsics = ParseIntrinsics(m, o.intrinsics);
  CheckFrameMemory(m, o.intrinsics, 128);
  o.fps = m.DoubleIn("fps", o.fps, 0.1, 10000, false, true);
  o.auto_exposure = m.Bool("auto_exposure", o.auto_exposure);
  o.exposure_s = m.DoubleIn("exposure_s", o.exposure_s, 0, 1, true);
  o.ae_percentile = m.DoubleIn("ae_percentile", o.ae_percentile, 0, 1, true);
  o.ae_target = m.DoubleIn("ae_target", o.ae_target, 0, 1, true);
  o.ae_metering = m.Choice("ae_metering", "percentile", {"percentile", "mean"}) == "mean"
                      ? AeMetering::kMean
                      : AeMetering::kPercentile;
  o.ae_mean_target = m.DoubleIn("ae_mean_target", o.ae_mean_target, 0, 1, true);
  o.jpeg_quality = int(m.IntIn("jpeg_quality", o.jpeg_quality, 0, 100));
  o.motion_blur = m.Bool("motion_blur", o.motion_blur);
  o.rolling_shutter = m.DoubleIn("rolling_shutter", o.rolling_shutter, 0, 1);
  o.sensitivity_e_per_nit_s =
      m.DoubleIn("sensitivity_e_per_nit_s", o.sensitivity_e_per_nit_s, 0, 1e9, true);
  o.gain = m.DoubleIn("gain", o.gain, 0, 1e4, true);
  o.full_well_e = m.DoubleIn("full_well_e", o.full_well_e, 10, 1e9);
  o.read_noise_e = m.DoubleIn("read_noise_e", o.read_noise_e, 0, 1e6);
  o.noise = m.Bool("noise", o.noise);
  o.samples_per_axis = int(m.IntIn("samples_per_axis", o.samples_per_axis, 1, 8));
  o.ambient_model = m.Choice("ambient_model", "overhead", {"overhead", "uniform"}) == "uniform"
                        ? AmbientModel::kUniform
                        : AmbientModel::kOverhead;
  o.aperture_mm = m.DoubleIn("aperture_mm", o.aperture_mm, 0, 200);
  o.focus_m = m.DoubleIn("focus_m", o.focus_m, 0.01, 1e4);
  o.vignetting = m.DoubleIn("vignetting", o.vignetting, 0, 1);
  o.bayer = m.Bool("bayer", o.bayer);
  o.demosaic = m.Choice("demosaic", "bilinear", {"bilinear", "edge_aware"}) == "edge_aware"
                   ? Demosaic::kEdgeAware
                   : Demosaic::kBilinear;
  o.prnu = m.DoubleIn("prnu", o.prnu, 0, 0.5);
  o.dsnu_e = m.DoubleIn("dsnu_e", o.dsnu_e, 0, 1e4);
  o.adc_bits = int(m.IntIn("adc_bits", o.adc_bits, 0, 16));
  o.sensor_seed = int(m.IntIn("sensor_seed", o.sensor_seed, 0, 2147483647));
  if (o.bayer && o.adc_bits == 0)  // named where the user wrote it
    throw m.Error(
        m.Has("adc_bits") ? "adc_bits" : "bayer",
        "bayer needs a raw ADC (adc_bits 8..16): OpenCV demosaics codes; or set bayer: false");
  ParsePlacement(m, &spec);
  Finish(m, o.Validate());
  return spec;
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  YamlMap root = YamlMap::LoadFile(path);
  return ParseScenario(root, path);
}

Scenario LoadScenarioFromTree(const YAML::Node& tree, const std::string& path) {
  if (!tree.IsMap()) throw InputError(path, "expected a YAML map at the top level");
  YamlMap root(tree, path, "");
  return ParseScenario(root, path);
}

namespace {

// A YAML tree as text that depends neither on its style (flow or block) nor
// on the order of its maps' keys: maps sorted by key, scalars length-prefixed.
std::string CanonicalYaml(const YAML::Node& n) {
  switch (n.Type()) {
    case YAML::NodeType::Map: {
      std::map<std::string, std::string> kv;
      for (const auto& p : n) kv[CanonicalYaml(p.first)] = CanonicalYaml(p.second);
      std::string s = "{";
      for (const auto& [k, v] : kv) s += k + ":" + v + ",";
      return s + "}";
    }
    case YAML::NodeType::Sequence: {
      std::string s = "[";
      for (const auto& item : n) s += CanonicalYaml(item) + ",";
      return s + "]";
    }
    case YAML::NodeType::Scalar:
      return std::to_string(n.Scalar().size()) + "'" + n.Scalar();
    default:
      return "~";
  }
}

}  // namespace

Scenario ParseScenario(YamlMap& root, const std::string& path) {
  Scenario sc;
  sc.file = path;
  sc.inputs = {path};
  sc.name = root.String("name");
  if (sc.name.empty()) throw root.Error("name", "must not be empty");
  for (char c : sc.name)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
      throw root.Error("name", "use letters, digits, '_' and '-' only");
  sc.description = root.String("description", "");
  sc.experiment = root.String("experiment");
  const ExperimentKind* kind = FindExperiment(sc.experiment);
  if (!kind) {
    std::vector<std::string> known;
    std::string list;
    for (const auto& e : Experiments())
      known.push_back(e.name), list += (list.empty() ? "" : ", ") + e.name;
    const std::string hint = DidYouMean(sc.experiment, known);
    throw InputError(root.Where("experiment"),
                     "unknown experiment '" + sc.experiment + "' (" +
                         (hint.empty() ? "" : "did you mean '" + hint + "'? ") + "known: " + list +
                         ")");
  }
  sc.seed = uint64_t(root.IntIn("seed", 0, 0, INT64_MAX));
  const std::string dir = std::filesystem::path(path).parent_path().string();

  YamlMap world = root.Map("world");
  size_t texels_left = 8192ull * 8192;  // checked from each texture's header before it is decoded
  for (YamlMap& om : world.MapList("objects"))
    sc.world.objects.push_back(ParseObject(om, dir, &sc.inputs, &texels_left));
  if (auto sun = world.OptionalMap("sun")) sc.world.sun = ParseSun(*sun);
  if (world.Has("lamps")) {
    std::vector<YamlMap> lamps = world.MapList("lamps");
    if (lamps.size() > 16) throw world.Error("lamps", "at most 16 lamps");
    for (YamlMap& lm : lamps) {
      PointLight l;
      l.position_m = lm.Vec3("position_m");  // required
      if (l.position_m.cwiseAbs().maxCoeff() > kMaxWorldM)
        throw lm.Error("position_m", "expected coordinates within +-1000 m");
      l.intensity_cd = lm.DoubleIn("intensity_cd", 100, 0, 1e6);
      // A spot: its beam angle and the point it is aimed at.
      l.beam_deg = lm.DoubleIn("beam_deg", 0, 0, 179);
      if (lm.Has("aim_m")) {
        if (l.beam_deg == 0) throw lm.Error("aim_m", "aims a spot: give its beam_deg too");
        const Eigen::Vector3d at = lm.Vec3("aim_m");
        if (at.cwiseAbs().maxCoeff() > kMaxWorldM)
          throw lm.Error("aim_m", "expected coordinates within +-1000 m");
        if (!((at - l.position_m).norm() > 1e-6))
          throw lm.Error("aim_m", "expected a point away from the lamp's position_m");
        l.aim = (at - l.position_m).normalized();
      }
      lm.ReportUnused();
      sc.world.lamps.push_back(l);
    }
  }
  world.ReportUnused();
  // What the world costs in memory, before the ray tracer builds it: objects and
  // triangles (Embree takes ~100 bytes each); texels were counted above.
  {
    size_t triangles = 0;
    for (const auto& o : sc.world.objects)
      triangles += o.type == ShapeType::kMesh       ? o.mesh.size()
                   : o.type == ShapeType::kCylinder ? 4 * size_t(o.segments)
                                                    : 12;
    if (sc.world.objects.size() > 10000)
      throw InputError(world.WhereMap(), "world: more than 10000 objects");
    if (triangles > 20000000)
      throw InputError(world.WhereMap(),
                       "world: " + std::to_string(triangles) +
                           " triangles, over the budget of 20000000 (~2 GB in the ray tracer)");
  }
  const std::string werr = sc.world.Validate();
  if (!werr.empty()) throw InputError(world.WhereMap(), "world: " + werr);

  YamlMap rig = root.Map("rig");
  if (auto m = rig.OptionalMap("depth_camera")) sc.depth_camera = ParseDepthCamera(*m);
  if (auto m = rig.OptionalMap("projector")) sc.projector = ParseProjector(*m);
  if (auto m = rig.OptionalMap("rgb_camera")) {
    sc.rgb_camera = ParseRgbCamera(*m);
    sc.rgb_camera_where = rig.Where("rgb_camera");
  }
  rig.ReportUnused();
  for (const std::string& sensor : kind->needs) {
    const bool present = sensor == "depth_camera" ? sc.depth_camera.has_value()
                         : sensor == "projector"  ? sc.projector.has_value()
                                                  : sc.rgb_camera.has_value();
    if (!present)
      throw InputError(rig.WhereMap(), "experiment " + sc.experiment + " needs rig." + sensor);
  }
  // The sun and the lamps light what the RGB camera sees, nothing else.
  if ((world.Has("sun") || world.Has("lamps")) && !sc.rgb_camera)
    throw world.Error(world.Has("sun") ? "sun" : "lamps",
                      "the sun and lamps light only the RGB camera's images, and this rig has "
                      "no rgb_camera (the depth camera's IR does not see them)");

  YamlMap trials = root.Map("trials");
  sc.trials = kind->parse(trials, sc);
  root.ReportUnused();
  {
    YAML::Node key = YAML::Clone(root.node());
    for (const char* k : {"name", "description", "seed"}) key.remove(k);
    // Each algorithm key: a key of trials, or a dotted path into its maps; a
    // map it leaves empty goes too (`aruco: {}` reads as no `aruco:`).
    for (const std::string& k : kind->algorithm_keys) {
      std::vector<std::pair<YAML::Node, std::string>> path;  // (map, key in it)
      YAML::Node at = key["trials"];
      std::string rest = k;
      for (size_t dot; at.IsMap() && (dot = rest.find('.')) != std::string::npos;
           rest = rest.substr(dot + 1)) {
        path.emplace_back(at, rest.substr(0, dot));
        at.reset(at[rest.substr(0, dot)]);  // (reset: rebinds; = would overwrite the tree)
      }
      if (!at.IsMap() || !at[rest]) continue;
      at.remove(rest);
      for (auto p = path.rbegin(); p != path.rend() && p->first[p->second].size() == 0; ++p)
        p->first.remove(p->second);
    }
    sc.frames_text = CanonicalYaml(key);
  }
  return sc;
}

}  // namespace procamsim
