#include "eval/tabletop_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <Eigen/Geometry>

#include "eval/input_error.h"
#include "eval/scenario_parse.h"
#include "sim/gltf_mesh.h"

namespace procamsim {

double TableTopZ(const Scene& world, int id) {
  double top = -INFINITY;
  for (const SceneObject& o : world.objects)
    if (o.id == id)
      for (const auto& v : o.WorldTriangles().vertices) top = std::max(top, double(v.z()));
  return top;
}

std::string NumText(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

namespace {

Eigen::Vector2d Range2(YamlMap& m, const std::string& key, const Eigen::Vector2d& fallback,
                       double lo, double hi) {
  if (!m.Has(key)) return fallback;
  const std::vector<double> v = m.Doubles(key, 2);
  if (v.size() != 2 || !(v[0] >= lo && v[0] <= v[1] && v[1] <= hi))
    throw m.Error(key, "expected [lo, hi] with " + NumText(lo) + " <= lo <= hi <= " + NumText(hi));
  return {v[0], v[1]};
}

}  // namespace

void ParseTableLayout(YamlMap& m, Scenario& sc, TabletopLayoutOptions* out) {
  auto l = m.OptionalMap("layout");
  if (!l) return;
  TabletopLayoutOptions& o = *out;
  if (l->Has("meshes")) {
    const std::string dir = std::filesystem::path(sc.file).parent_path().string();
    for (YamlMap& mm : l->MapList("meshes")) {
      const std::string file = mm.String("file");
      const std::filesystem::path path = ResolvePath(dir, file);
      sc.inputs.push_back(path.string());
      const double scale = mm.DoubleIn("scale", 1.0, 0, 1e6, true);
      const std::string name = mm.String("name", path.stem().string());
      TriangleMesh mesh;
      // Every layout object holds its own copy: 64 objects of this at most.
      try {
        mesh = LoadGltfMesh(path.string(), 200000, &sc.inputs);  // (+ its buffers)
      } catch (const AssetError& e) {
        throw mm.Error("file", std::string("cannot load mesh: ") + e.what());
      }
      for (auto& v : mesh.vertices) v *= float(scale);
      TableMeshModel model = TableMeshModel::FromMesh(name, std::move(mesh));
      if (!(model.size_m.minCoeff() >= 0.005 && model.size_m.maxCoeff() <= 2))
        throw mm.Error("file", path.string() + ": times scale " + NumText(scale) + " it measures " +
                                   NumText(model.size_m.x()) + " x " + NumText(model.size_m.y()) +
                                   " x " + NumText(model.size_m.z()) +
                                   " m; a table object must be 5 mm to 2 m in every direction");
      o.meshes.push_back(std::move(model));
      mm.ReportUnused();
    }
  }
  o.mesh_fraction = l->DoubleIn("mesh_fraction", o.meshes.empty() ? 0.0 : 0.5, 0, 1);
  if (o.mesh_fraction > 0 && o.meshes.empty())
    throw l->Error("mesh_fraction", "mesh_fraction needs meshes: [{file: ..., scale: ...}]");
  if (l->Has("objects")) {
    const std::vector<double> n = l->Doubles("objects", 2);
    if (n.size() != 2 || n[0] != std::floor(n[0]) || n[1] != std::floor(n[1]) || !(n[0] >= 0) ||
        !(n[0] <= n[1]) || !(n[1] <= 64))
      throw l->Error("objects", "expected [min, max], whole numbers, 0 <= min <= max <= 64");
    o.min_objects = int(n[0]), o.max_objects = int(n[1]);
  }
  if (l->Has("region_m")) {
    const std::vector<double> r = l->Doubles("region_m", 4);
    if (r.size() != 4 || !(r[0] < r[2] && r[1] < r[3]) ||
        !(std::abs(r[0]) <= kMaxWorldM && std::abs(r[1]) <= kMaxWorldM &&
          std::abs(r[2]) <= kMaxWorldM && std::abs(r[3]) <= kMaxWorldM))
      throw l->Error("region_m", "expected [x_min, y_min, x_max, y_max] in metres, min < max");
    o.region_min_m = {r[0], r[1]}, o.region_max_m = {r[2], r[3]};
  }
  o.can_fraction = l->DoubleIn("can_fraction", o.can_fraction, 0, 1);
  o.box_side_m = Range2(*l, "box_side_m", o.box_side_m, 0.005, 2);
  o.box_height_m = Range2(*l, "box_height_m", o.box_height_m, 0.005, 2);
  o.can_radius_m = Range2(*l, "can_radius_m", o.can_radius_m, 0.0025, 1);
  o.can_height_m = Range2(*l, "can_height_m", o.can_height_m, 0.005, 2);
  o.move_distance_m = Range2(*l, "move_distance_m", o.move_distance_m, 0, 10);
  o.min_gap_m = l->DoubleIn("min_gap_m", o.min_gap_m, 0, 1);
  o.ir_reflectivity = l->DoubleIn("ir_reflectivity", o.ir_reflectivity, 0, 1);
  const double room =
      std::min(o.region_max_m.x() - o.region_min_m.x(), o.region_max_m.y() - o.region_min_m.y());
  for (const TableMeshModel& mm : o.meshes)
    if (2 * mm.bound_radius_m > room)
      throw l->Error("meshes", "mesh '" + mm.name + "' needs a circle " +
                                   NumText(2 * mm.bound_radius_m) +
                                   " m across and region_m is only " + NumText(room) +
                                   " m wide: it could never be placed");
  Finish(*l, o.Validate());
}

void CheckUnderCamera(YamlMap& m, const TabletopLayoutOptions& layout,
                      const TableHandOptions& hands, double camera_above_table_m,
                      double min_range_m) {
  double tallest = 0;
  if (layout.can_fraction < 1) tallest = std::max(tallest, layout.box_height_m.y());
  if (layout.can_fraction > 0) tallest = std::max(tallest, layout.can_height_m.y());
  if (layout.mesh_fraction > 0)
    for (const TableMeshModel& mm : layout.meshes) tallest = std::max(tallest, mm.size_m.z());
  if (!(tallest < camera_above_table_m - 0.05))
    throw m.Error("layout", "objects up to " + NumText(tallest) +
                                " m tall would reach the depth camera, " +
                                NumText(camera_above_table_m) + " m above the table top");
  if (hands.chance > 0 && !(hands.height_m.x() < camera_above_table_m - min_range_m))
    throw m.Error("hands", "hands at least " + NumText(hands.height_m.x()) +
                               " m above the table are within the depth camera's near limit (it "
                               "is " +
                               NumText(camera_above_table_m) +
                               " m above the table top, min_range_m " + NumText(min_range_m) +
                               "): none could be measured");
}

void ParseTableChanges(YamlMap& m, TableChanges* t) {
  auto c = m.OptionalMap("changes");
  if (!c) return;
  t->p_move = c->DoubleIn("move", t->p_move, 0, 1);
  t->p_add = c->DoubleIn("add", t->p_add, 0, 1);
  t->p_remove = c->DoubleIn("remove", t->p_remove, 0, 1);
  if (t->p_move + t->p_add + t->p_remove > 1 + 1e-12)
    throw c->Error("move", "move + add + remove are chances of one change a frame: at most 1");
  c->ReportUnused();
}

void ParseTableHands(YamlMap& m, TableHandOptions* o) {
  auto h = m.OptionalMap("hands");
  if (!h) return;
  o->chance = h->DoubleIn("chance", o->chance, 0, 1);
  o->height_m = Range2(*h, "height_m", o->height_m, 0, 2);
  o->scale = Range2(*h, "scale", o->scale, 0.3, 2);
  o->yaw_deg = h->DoubleIn("yaw_deg", o->yaw_deg, 0, 180);
  o->pitch_deg = Range2(*h, "pitch_deg", o->pitch_deg, -60, 60);
  o->right_fraction = h->DoubleIn("right_fraction", o->right_fraction, 0, 1);
  o->clearance_m = h->DoubleIn("clearance_m", o->clearance_m, 0, 0.5);
  o->skin_albedo = ParseAlbedo(*h, "skin_albedo", o->skin_albedo);
  o->ir_reflectivity = h->DoubleIn("ir_reflectivity", o->ir_reflectivity, 0, 1);
  Finish(*h, o->Validate());
}

nlohmann::json HandTruth(const std::optional<TableHand>& hand) {
  if (!hand) return nullptr;
  const HandModel m = PoseHand(hand->options, hand->joints);
  nlohmann::json landmarks = nlohmann::json::array();
  for (const auto& l : m.landmarks_in_hand) {
    const Eigen::Vector3d w = hand->world_from_hand * l;
    landmarks.push_back({w.x(), w.y(), w.z()});
  }
  const Eigen::Vector3d elbow = hand->world_from_hand * m.elbow_in_hand;
  return {{"id", kHandObjectId},
          {"right", hand->options.right},
          {"scale", hand->options.scale},
          {"landmarks_m", landmarks},
          {"elbow_m", {elbow.x(), elbow.y(), elbow.z()}}};
}

const SceneObject& CheckTable(YamlMap& m, const Scene& world, int table_id) {
  const SceneObject* table = nullptr;
  for (const SceneObject& o : world.objects)
    if (o.id == table_id) table = &o;
  const Eigen::Vector3d up = table->world_from_object.linear() * Eigen::Vector3d::UnitZ();
  if ((table->type != ShapeType::kBox && table->type != ShapeType::kPlane) || up.z() < 1 - 1e-9 ||
      (table->type == ShapeType::kPlane && table->bow_m != Eigen::Vector2d::Zero()))
    throw m.Error("table_object_id",
                  "the table must be a flat box or plane with its top level "
                  "(turned about z at most)");
  return *table;
}

std::string LayoutRegionWhere(YamlMap& m) {
  if (auto l = m.OptionalMap("layout"))
    if (l->Has("region_m")) return l->Where("region_m");
  return m.WhereMap();
}

void CheckTableAndLayout(YamlMap& m, const Scene& world, int table_id,
                         const TabletopLayoutOptions& layout, int frames_per_scene) {
  const SceneObject* table = &CheckTable(m, world, table_id);
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector3d corner(k & 1 ? layout.region_max_m.x() : layout.region_min_m.x(),
                                 k & 2 ? layout.region_max_m.y() : layout.region_min_m.y(), 0);
    const Eigen::Vector3d c = table->world_from_object.inverse() * corner;
    if (std::abs(c.x()) > 0.5 * table->size_m.x() + 1e-9 ||
        std::abs(c.y()) > 0.5 * table->size_m.y() + 1e-9)
      throw InputError(LayoutRegionWhere(m),
                       "layout.region_m must lie on the table's top (object " +
                           std::to_string(table_id) + "): its corner (" + NumText(corner.x()) +
                           ", " + NumText(corner.y()) + ") is off it");
  }
  const int last_id = layout.first_id + layout.max_objects + frames_per_scene;
  for (const SceneObject& o : world.objects)
    if (o.id >= layout.first_id && o.id <= last_id)
      throw InputError(m.WhereMap(), "world object id " + std::to_string(o.id) +
                                         " is in the range the table's objects take (" +
                                         std::to_string(layout.first_id) + ".." +
                                         std::to_string(last_id) + ")");
  // The smallest object must fit the region at all.
  const double smallest = std::min(layout.box_side_m.x(), 2 * layout.can_radius_m.x());
  const Eigen::Vector2d extent = layout.region_max_m - layout.region_min_m;
  if (layout.max_objects > 0 && extent.minCoeff() < smallest)
    throw InputError(LayoutRegionWhere(m),
                     "layout.region_m is " + NumText(extent.x()) + " x " + NumText(extent.y()) +
                         " m: no object fits (the smallest is " + NumText(smallest) + " m across)");
}

void CheckImageBudget(YamlMap& m, const Scenario& sc, const std::string& experiment,
                      double per_depth_px, double per_rgb_px, double per_projector_px) {
  double need = 0;
  std::string what;
  auto add = [&](const CameraIntrinsics& k, double per_px, const char* name) {
    if (per_px <= 0) return;
    need += per_px * k.width * k.height;
    what += what.empty() ? name : std::string(", ") + name;
  };
  if (sc.depth_camera) add(sc.depth_camera->sensor.intrinsics, per_depth_px, "depth");
  if (sc.projector) add(sc.projector->options.intrinsics, per_projector_px, "projector");
  if (sc.rgb_camera) add(sc.rgb_camera->options.intrinsics, per_rgb_px, "RGB camera");
  if (need > 4.0 * (1ull << 30)) {
    char gib[32];
    std::snprintf(gib, sizeof gib, "%.1f", need / (1ull << 30));
    throw InputError(m.WhereMap(), experiment + " needs about " + gib +
                                       " GiB for the rig's image sizes (" + what +
                                       "), over its 4 GiB budget: smaller images");
  }
}

Eigen::Vector3d RandomUnitVector(Rng& rng) {
  Eigen::Vector3d v;
  do v = {rng.Normal(), rng.Normal(), rng.Normal()};
  while (v.norm() < 1e-9);
  return v.normalized();
}

Rigid3 RandomRigidError(Rng& rng, double rotation_deg, double translation_mm) {
  Rigid3 err = Rigid3::Identity();
  err.linear() =
      Eigen::AngleAxisd(rotation_deg * M_PI / 180, RandomUnitVector(rng)).toRotationMatrix();
  err.translation() = translation_mm * 1e-3 * RandomUnitVector(rng);
  return err;
}

std::vector<TableFrameItems> TableLayoutFrames(uint64_t seed, int scenes, int frames_per_scene,
                                               const TabletopLayoutOptions& layout,
                                               const TableChanges& ch) {
  std::vector<TableFrameItems> out;
  for (int s = 0; s < scenes; ++s) {
    Rng rng(StreamKey(seed, uint64_t(s), "tabletop_layout"));
    TabletopLayout l(layout, rng);
    for (int f = 0; f < frames_per_scene; ++f) {
      bool changed = f == 0;
      if (f > 0)
        changed = l.Step(rng, ch.p_move, ch.p_add, ch.p_remove) != TabletopLayout::Change::kNone;
      out.push_back({s, f, changed, l.items()});
    }
  }
  return out;
}

}  // namespace procamsim
