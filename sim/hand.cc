#include "sim/hand.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>

#include <Eigen/Geometry>
#include "core/util/options.h"

namespace procamsim {

std::string HandOptions::Validate() const {
  if (!(scale > 0.2 && scale < 3)) return "hand scale must be in (0.2, 3)";
  if (!(finger_width_scale > 0.3 && finger_width_scale < 3))
    return "finger_width_scale must be in (0.3, 3)";
  if (capsule_segments < 6 || capsule_segments > 256) return "capsule_segments must be in [6, 256]";
  return "";
}

HandJoints HandJoints::Of(HandPose pose) {
  HandJoints j;
  const double d = M_PI / 180;
  switch (pose) {
    case HandPose::kFlat:
      j.flex = {
          {{0.1, 0.05, 0.05}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}}};
      j.spread = {0.6, 0.12, 0.0, -0.12, -0.25};
      break;
    case HandPose::kPoint:  // index straight, the others curled
      j.flex = {{{0.6, 0.5, 0.4},
                 {0.05, 0.05, 0.05},
                 {80 * d, 95 * d, 60 * d},
                 {85 * d, 95 * d, 60 * d},
                 {90 * d, 95 * d, 60 * d}}};
      j.spread = {0.3, 0.0, 0.0, 0.0, 0.0};
      break;
    case HandPose::kPinch:  // thumb and index tips meet
      j.flex = {{{0.9, 0.6, 0.5},
                 {35 * d, 50 * d, 35 * d},
                 {20 * d, 30 * d, 20 * d},
                 {20 * d, 30 * d, 20 * d},
                 {20 * d, 30 * d, 20 * d}}};
      j.spread = {0.4, 0.0, 0.0, -0.05, -0.1};
      break;
    case HandPose::kFist:
      j.flex = {{{0.9, 0.8, 0.7},
                 {85 * d, 100 * d, 65 * d},
                 {85 * d, 100 * d, 65 * d},
                 {85 * d, 100 * d, 65 * d},
                 {85 * d, 100 * d, 65 * d}}};
      j.spread = {0.2, 0.0, 0.0, 0.0, 0.0};
      break;
  }
  return j;
}

HandJoints HandJoints::Blend(const std::map<HandPose, double>& weights) {
  HandJoints out;
  double total = 0;
  for (const auto& [pose, w] : weights) total += w;
  if (total <= 0) return Of(HandPose::kFlat);
  for (const auto& [pose, w] : weights) {
    const HandJoints j = Of(pose);
    for (int f = 0; f < 5; ++f) {
      for (int k = 0; k < 3; ++k) out.flex[f][k] += j.flex[f][k] * w / total;
      out.spread[f] += j.spread[f] * w / total;
    }
  }
  return out;
}

HandJoints HandJoints::FromWeights(const std::vector<double>& w) {
  std::map<HandPose, double> m;
  const HandPose poses[] = {HandPose::kPoint, HandPose::kFlat, HandPose::kPinch, HandPose::kFist};
  for (size_t i = 0; i < w.size() && i < 4; ++i) m[poses[i]] = w[i];
  return Blend(m);
}

HandModel PoseHand(const HandOptions& o, const HandJoints& j) {
  RequireValid(o, "HandOptions");
  // Adult segment lengths (m) and radii: metacarpal base offsets from the
  // wrist, then proximal / middle / distal phalanges.
  struct Finger {
    Eigen::Vector3d base;  // MCP (thumb: CMC) in the hand frame, right hand
    std::array<double, 3> len;
    double radius;
  };
  const Finger fingers[5] = {
      {{0.025, 0.030, -0.010}, {0.045, 0.035, 0.030}, 0.0105},  // thumb: CMC->MCP, MCP->IP, IP->TIP
      {{0.023, 0.095, 0.0}, {0.045, 0.026, 0.022}, 0.0090},     // index
      {{0.003, 0.098, 0.0}, {0.050, 0.030, 0.024}, 0.0092},     // middle
      {{-0.016, 0.093, 0.0}, {0.046, 0.028, 0.023}, 0.0087},    // ring
      {{-0.033, 0.083, 0.0}, {0.036, 0.021, 0.020}, 0.0078},    // pinky
  };
  const double s = o.scale, side = o.right ? 1.0 : -1.0;
  HandModel m;
  m.landmarks_in_hand[0] = Eigen::Vector3d::Zero();
  m.joint_rotation_in_hand[0] = Eigen::Matrix3d::Identity();
  m.radius_m[0] = 0.022 * s;
  for (int f = 0; f < 5; ++f) {
    const Finger& F = fingers[f];
    const int first = 1 + 4 * f;
    Eigen::Vector3d p(side * F.base.x() * s, F.base.y() * s, F.base.z() * s);
    m.landmarks_in_hand[first] = p;
    m.radius_m[first] = F.radius * s * o.finger_width_scale;
    // Direction: along +y, spread about z (thumb also points outwards), flexion bends towards -z
    // (palm). Spread turns a finger towards the thumb side (+x for a right hand); the thumb also
    // starts turned out and rolled towards the palm.
    const double spread = f == 0 ? 0.8 + j.spread[0] : j.spread[f];
    Eigen::Matrix3d R =
        Eigen::AngleAxisd(-side * spread, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    if (f == 0) R = R * Eigen::AngleAxisd(-side * 0.6, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (int k = 0; k < 3; ++k) {
      // Finger flexion bends towards the palm (-z); the thumb's sweeps across
      // the palm towards the fingers (about its own z) and a little palmward.
      if (f == 0)
        R = R *
            Eigen::AngleAxisd(side * j.flex[0][k], Eigen::Vector3d::UnitZ()).toRotationMatrix() *
            Eigen::AngleAxisd(-0.5 * j.flex[0][k], Eigen::Vector3d::UnitX()).toRotationMatrix();
      else
        R = R * Eigen::AngleAxisd(-j.flex[f][k], Eigen::Vector3d::UnitX()).toRotationMatrix();
      m.joint_rotation_in_hand[first + k] = R;
      p += R * Eigen::Vector3d(0, F.len[k] * s, 0);
      m.landmarks_in_hand[first + 1 + k] = p;
      m.radius_m[first + 1 + k] = F.radius * s * o.finger_width_scale * (1.0 - 0.08 * (k + 1));
      m.bones.emplace_back(first + k, first + 1 + k);
    }
    m.joint_rotation_in_hand[first + 3] = R;
    m.bones.emplace_back(0, first);  // palm (metacarpal) capsules
  }
  // The index fingertip pad: the tip's skin on the palm side, half a radius back.
  const Eigen::Vector3d tip = m.landmarks_in_hand[8], dip = m.landmarks_in_hand[7];
  const Eigen::Vector3d axis = (tip - dip).normalized();
  Eigen::Vector3d palmward = -Eigen::Vector3d::UnitZ();
  palmward = (palmward - palmward.dot(axis) * axis).normalized();
  m.index_pad_in_hand = tip + m.radius_m[8] * palmward;
  // Palm fill between the metacarpals, and the forearm towards -y.
  m.bones.emplace_back(5, 17);
  m.bones.emplace_back(2, 5);
  m.elbow_in_hand = Eigen::Vector3d(0, -0.25 * s, 0.02 * s);
  return m;
}

const std::array<std::string, 21>& HandJointNames() {
  static const std::array<std::string, 21> names = {
      "wrist",      "thumb_cmc", "thumb_mcp", "thumb_ip",   "thumb_tip",  "index_mcp",
      "index_pip",  "index_dip", "index_tip", "middle_mcp", "middle_pip", "middle_dip",
      "middle_tip", "ring_mcp",  "ring_pip",  "ring_dip",   "ring_tip",   "pinky_mcp",
      "pinky_pip",  "pinky_dip", "pinky_tip"};
  return names;
}

Rigid3 HandJointPose(const HandModel& m, int i) {
  Rigid3 g = Rigid3::Identity();
  g.linear() = m.joint_rotation_in_hand[i];
  g.translation() = m.landmarks_in_hand[i];
  return g;
}

namespace {
// The joint whose motion carries landmark i (its parent in the chain; the wrist for the MCPs /
// CMC).
int Driver(int i) { return i == 0 || (i - 1) % 4 == 0 ? 0 : i - 1; }
int ParentJoint(int i) { return i == 0 ? -1 : Driver(i); }
}  // namespace

SkinnedMesh MakeSkinnedHand(const HandOptions& o) {
  const HandModel rest = PoseHand(o, HandJoints::Of(HandPose::kFlat));
  SkinnedMesh sk;
  std::vector<Eigen::Isometry3d> g(21);
  for (int i = 0; i < 21; ++i) {
    g[i] = HandJointPose(rest, i);
    sk.joint_names.push_back(HandJointNames()[i]);
    sk.parent.push_back(ParentJoint(i));
    sk.bind_local.push_back(i == 0 ? g[i] : Eigen::Isometry3d(g[ParentJoint(i)].inverse() * g[i]));
    sk.inverse_bind.push_back(g[i].inverse());
  }
  auto add = [&](const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra, double rb,
                 auto weight_of) {
    const TriangleMesh m = CapsuleMesh(a, b, ra, rb, o.capsule_segments);
    const int base = int(sk.bind.vertices.size());
    const Eigen::Vector3d axis = b - a;
    for (const auto& v : m.vertices) {
      const double t = (v.cast<double>() - a).dot(axis) / axis.squaredNorm();
      sk.bind.vertices.push_back(v);
      const auto [j0, w0, j1] = weight_of(t);  // weight w0 on j0, the rest on j1
      sk.joints.push_back({uint16_t(j0), uint16_t(j1), 0, 0});
      sk.weights.push_back({float(w0), float(1 - w0), 0.f, 0.f});
    }
    for (const auto& tri : m.triangles)
      sk.bind.triangles.emplace_back(tri + Eigen::Vector3i::Constant(base));
  };
  for (const auto& [a, b] : rest.bones) {
    const Eigen::Vector3d& la = rest.landmarks_in_hand[a];
    const Eigen::Vector3d& lb = rest.landmarks_in_hand[b];
    if (b == a + 1 && a != 0) {
      // A finger bone: follows joint a, half with a's parent at the knuckle.
      add(la, lb, rest.radius_m[a], rest.radius_m[b], [a = a](double t) {
        const double wp = 0.5 * std::clamp(1 - t / 0.25, 0.0, 1.0);
        return std::tuple<int, double, int>(a, 1 - wp, Driver(a));
      });
    } else {
      add(la, lb, rest.radius_m[a], rest.radius_m[b], [a = a, b = b](double t) {
        return std::tuple<int, double, int>(Driver(a), 1 - std::clamp(t, 0.0, 1.0), Driver(b));
      });
    }
  }
  add(rest.landmarks_in_hand[0], rest.elbow_in_hand, rest.radius_m[0], 0.03 * o.scale,
      [](double) { return std::tuple<int, double, int>(0, 1.0, 0); });
  // The pairs above may name one joint twice (the palm's and forearm's bones
  // both follow the wrist) or leave a weight at 0: in glTF form, one slot per joint.
  sk.NormalizeInfluences();
  return sk;
}

std::vector<Eigen::Isometry3d> HandSkeletonPoses(const SkinnedMesh& mesh, const HandModel& model) {
  std::vector<Eigen::Isometry3d> poses;
  for (const auto& name : mesh.joint_names) {
    const auto& names = HandJointNames();
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw std::invalid_argument("skinned mesh joint '" + name + "' is not a hand joint");
    poses.push_back(HandJointPose(model, int(it - names.begin())));
  }
  return poses;
}

TriangleMesh CapsuleMesh(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double ra, double rb,
                         int n) {
  // A cylinder from a to b with hemispherical caps (a tapered capsule): rings
  // of n vertices, n/2 rings per cap.
  TriangleMesh m;
  Eigen::Vector3d axis = b - a;
  const double len = axis.norm();
  axis = len > 1e-12 ? Eigen::Vector3d(axis / len) : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d u = axis.unitOrthogonal(), v = axis.cross(u);
  const int cap = std::max(2, n / 4);
  std::vector<std::pair<Eigen::Vector3d, double>> rings;  // (centre, radius) along the axis
  for (int i = cap; i >= 1; --i) {
    const double t = M_PI / 2 * i / cap;
    rings.emplace_back(a - axis * (ra * std::sin(t)), ra * std::cos(t));
  }
  rings.emplace_back(a, ra);
  rings.emplace_back(b, rb);
  for (int i = 1; i <= cap; ++i) {
    const double t = M_PI / 2 * i / cap;
    rings.emplace_back(b + axis * (rb * std::sin(t)), rb * std::cos(t));
  }
  const int tip0 = 0;
  m.vertices.push_back((a - axis * ra).cast<float>());
  for (const auto& [c, r] : rings)
    for (int k = 0; k < n; ++k) {
      const double ph = 2 * M_PI * k / n;
      m.vertices.push_back((c + r * (std::cos(ph) * u + std::sin(ph) * v)).cast<float>());
    }
  const int tip1 = int(m.vertices.size());
  m.vertices.push_back((b + axis * rb).cast<float>());
  const int nr = int(rings.size());
  for (int k = 0; k < n; ++k) m.triangles.emplace_back(tip0, 1 + (k + 1) % n, 1 + k);
  for (int r = 0; r + 1 < nr; ++r)
    for (int k = 0; k < n; ++k) {
      const int a0 = 1 + r * n + k, a1 = 1 + r * n + (k + 1) % n, b0 = a0 + n, b1 = a1 + n;
      m.triangles.emplace_back(a0, a1, b1);
      m.triangles.emplace_back(a0, b1, b0);
    }
  const int last = 1 + (nr - 1) * n;
  for (int k = 0; k < n; ++k) m.triangles.emplace_back(tip1, last + k, last + (k + 1) % n);
  return m;
}

SceneObject HandObject(int id, const HandOptions& o, const HandModel& h,
                       const Rigid3& world_from_hand, const Material& material) {
  SceneObject obj;
  obj.id = id;
  obj.type = ShapeType::kMesh;
  obj.material = material;
  for (const auto& [i, j] : h.bones)
    obj.mesh.Append(CapsuleMesh(h.landmarks_in_hand[i], h.landmarks_in_hand[j], h.radius_m[i],
                                h.radius_m[j], o.capsule_segments));
  obj.mesh.Append(CapsuleMesh(h.landmarks_in_hand[0], h.elbow_in_hand, h.radius_m[0],
                              0.03 * o.scale, o.capsule_segments));
  obj.world_from_object = world_from_hand;
  return obj;
}

}  // namespace procamsim
