#include "sim/gltf_mesh.h"

#include <cstring>
#include <filesystem>
#include <algorithm>
#include <fstream>
#include <functional>

#include <Eigen/Geometry>
#include <tiny_gltf.h>

namespace procamsim {
namespace {

Eigen::Matrix4d NodeMatrix(const tinygltf::Node& n) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (n.matrix.size() == 16) {
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = n.matrix[i];  // column-major
    return m;
  }
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  if (n.translation.size() == 3)
    a.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    a.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2])
                 .normalized());
  if (n.scale.size() == 3) a.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return a.matrix();
}

// The accessor `index` names (for `what`: "POSITION", "indices", ...).
const tinygltf::Accessor& AccessorAt(const tinygltf::Model& model, int index,
                                     const std::string& what, const std::string& path) {
  if (index < 0 || index >= int(model.accessors.size()))
    throw AssetError(path + ": " + what + " refers to accessor " + std::to_string(index) +
                     ", which does not exist (" + std::to_string(model.accessors.size()) +
                     " accessors)");
  return model.accessors[index];
}

const unsigned char* AccessorData(const tinygltf::Model& model, const tinygltf::Accessor& acc,
                                  size_t elem_size, size_t* stride, const std::string& path) {
  if (acc.sparse.isSparse) throw AssetError(path + ": sparse accessors are not supported");
  if (acc.bufferView < 0 || acc.bufferView >= int(model.bufferViews.size()))
    throw AssetError(path + ": accessor without a valid bufferView");
  const auto& view = model.bufferViews[acc.bufferView];
  if (view.buffer < 0 || view.buffer >= int(model.buffers.size()))
    throw AssetError(path + ": bufferView without a buffer");
  const auto& buf = model.buffers[view.buffer];
  *stride = view.byteStride ? view.byteStride : elem_size;
  const size_t begin = view.byteOffset + acc.byteOffset;
  const size_t need = acc.count ? begin + (acc.count - 1) * *stride + elem_size : begin;
  if (need > buf.data.size() ||
      acc.byteOffset + (acc.count ? (acc.count - 1) * *stride + elem_size : 0) > view.byteLength)
    throw AssetError(path + ": accessor runs past the end of its buffer (corrupt file?)");
  return buf.data.data() + begin;
}

bool IsBinary(const std::string& path) {
  return path.size() >= 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
}

constexpr uintmax_t kMaxGltfBytes = 256u << 20;

// Every file tinygltf reads (the asset, its external buffers) is a regular
// file of at most 256 MiB: no FIFO, device or sparse giant. `files` (a
// std::vector<std::string>*, or null) collects the paths read.
bool ReadBoundedFile(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                     void* files) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    if (err) *err += path + " is not a regular file";
    return false;
  }
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxGltfBytes) {
    if (err) *err += path + " is larger than 256 MiB";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  out->resize(size_t(size));
  in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size));
  if (!in) {
    if (err) *err += "cannot read " + path;
    return false;
  }
  if (files) static_cast<std::vector<std::string>*>(files)->push_back(path);
  return true;
}

// tinygltf's own check opens the file (and blocks forever on a FIFO).
bool RegularFileExists(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

// JSON nested deeper than this is refused before the recursive JSON parser sees it
// (an "extras" 100000 arrays deep overflowed the stack).
int JsonDepth(const unsigned char* p, size_t n) {
  int depth = 0, max_depth = 0;
  bool in_string = false, escaped = false;
  for (size_t i = 0; i < n; ++i) {
    const char c = char(p[i]);
    if (in_string) {
      if (escaped)
        escaped = false;
      else if (c == '\\')
        escaped = true;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      max_depth = std::max(max_depth, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return max_depth;
}

tinygltf::Model ReadModel(const std::string& path, std::vector<std::string>* files) {
  std::error_code ec;
  const auto st = std::filesystem::status(path, ec);
  if (!std::filesystem::exists(st)) throw AssetError(path + ": no such file");
  if (std::filesystem::is_directory(st))
    throw AssetError(path + ": is a directory, not a glTF file");
  if (!std::filesystem::is_regular_file(st))
    throw AssetError(path + ": is not a regular file (a device or a pipe?)");
  std::vector<unsigned char> bytes;
  std::string err, warn;
  if (!ReadBoundedFile(&bytes, &err, path, nullptr)) throw AssetError(path + ": " + err);
  const bool binary = IsBinary(path);
  // The JSON: the whole .gltf, or a .glb's first chunk (12-byte header, then length, type).
  size_t json_begin = 0, json_size = bytes.size();
  if (binary && bytes.size() >= 20) {
    uint32_t len = 0;
    std::memcpy(&len, bytes.data() + 12, 4);
    json_begin = 20, json_size = std::min<size_t>(len, bytes.size() - 20);
  }
  if (JsonDepth(bytes.data() + json_begin, json_size) > 64)
    throw AssetError(path + ": JSON nested more than 64 levels deep");
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  loader.SetFsCallbacks({&RegularFileExists, &tinygltf::ExpandFilePath, &ReadBoundedFile,
                         &tinygltf::WriteWholeFile, files});
  // Images are never decoded: procamsim uses no glTF texture, and stb_image
  // allocates what a PNG header claims (a 3 MB .gltf of four 12000x12000
  // zero PNGs took 2.9 GB).
  loader.SetImageLoader([](tinygltf::Image*, const int, std::string*, std::string*, int, int,
                           const unsigned char*, int, void*) { return true; },
                        nullptr);
  const std::string base_dir = std::filesystem::absolute(path).parent_path().string();
  const bool ok = binary ? loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                                       unsigned(bytes.size()), base_dir)
                         : loader.LoadASCIIFromString(&model, &err, &warn,
                                                      reinterpret_cast<const char*>(bytes.data()),
                                                      unsigned(bytes.size()), base_dir);
  if (!ok) {
    std::string msg = err.empty() ? "cannot read glTF" : err;
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
    for (auto& c : msg)
      if (c == '\n') c = ' ';
    // tinygltf quotes what it failed on, a whole base64 buffer at times.
    if (msg.size() > 300) msg = msg.substr(0, 300) + "... (corrupt file?)";
    throw AssetError(path + ": " + msg);
  }
  return model;
}

void WriteModel(tinygltf::Model& model, const std::string& path, bool binary) {
  model.asset.version = "2.0";
  model.asset.generator = kGltfSignature;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, path, true, true, !binary, binary))
    throw AssetError(path + ": cannot write glTF");
}

// Triangle indices of a primitive (or 0..n-1 without an index accessor), checked against n
// vertices.
std::vector<int> PrimitiveIndices(const tinygltf::Model& model, const tinygltf::Primitive& prim,
                                  size_t n, const std::string& path) {
  std::vector<int> idx;
  if (prim.indices >= 0) {
    const auto& iacc = AccessorAt(model, prim.indices, "indices", path);
    const size_t es = iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                      : iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                      : iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                                     : 0;
    if (!es) throw AssetError(path + ": unsupported index type");
    size_t stride;
    const unsigned char* q = AccessorData(model, iacc, es, &stride, path);
    for (size_t i = 0; i < iacc.count; ++i) {
      uint32_t v = 0;
      std::memcpy(&v, q + i * stride, es);
      if (v >= n) throw AssetError(path + ": index out of range (corrupt file?)");
      idx.push_back(int(v));
    }
  } else {
    for (size_t i = 0; i < n; ++i) idx.push_back(int(i));
  }
  return idx;
}

// Appends `bytes` to buffer 0 as a new bufferView; returns its index.
int AddView(tinygltf::Model& model, const void* bytes, size_t n, int target) {
  if (model.buffers.empty()) model.buffers.emplace_back();
  auto& data = model.buffers[0].data;
  while (data.size() % 4) data.push_back(0);
  tinygltf::BufferView view;
  view.buffer = 0, view.byteOffset = data.size(), view.byteLength = n, view.target = target;
  data.insert(data.end(), static_cast<const unsigned char*>(bytes),
              static_cast<const unsigned char*>(bytes) + n);
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size()) - 1;
}

// A node rotation (x, y, z, w) as glTF wants it: a unit quaternion whose
// components are float-rounded and within [-1, 1] (a double quaternion of a
// rotation matrix can come out at 1.0000000000000002).
std::vector<double> GltfRotation(const Eigen::Matrix3d& r) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(r).normalized();
  std::vector<double> xyzw;
  for (double c : {q.x(), q.y(), q.z(), q.w()})
    xyzw.push_back(double(std::clamp(float(c), -1.f, 1.f)));
  return xyzw;
}

int AddAccessor(tinygltf::Model& model, int view, int component, int type, size_t count) {
  tinygltf::Accessor a;
  a.bufferView = view, a.componentType = component, a.type = type, a.count = count;
  model.accessors.push_back(a);
  return int(model.accessors.size()) - 1;
}

}  // namespace

TriangleMesh LoadGltfMesh(const std::string& path, size_t max_triangles,
                          std::vector<std::string>* files) {
  const tinygltf::Model model = ReadModel(path, files);
  TriangleMesh out;
  // A node may be a child of several (a DAG): instances are bounded, as are the
  // triangles they make (40 nodes with two shared children each expand to 2^40),
  // each primitive's counted before it is built.
  size_t instances = 0;
  constexpr size_t kMaxInstances = 100000;
  const size_t kMaxTriangles = std::min(max_triangles, kMaxGltfTriangles);
  std::function<void(int, const Eigen::Matrix4d&, int)> visit = [&](int node_index,
                                                                    const Eigen::Matrix4d& parent,
                                                                    int depth) {
    if (node_index < 0 || node_index >= int(model.nodes.size()) || depth > 64)
      throw AssetError(path + ": bad node reference");
    if (++instances > kMaxInstances)
      throw AssetError(
          path +
          ": the node hierarchy expands to more than 100000 node instances (shared children?)");
    const auto& node = model.nodes[node_index];
    const Eigen::Matrix4d world = parent * NodeMatrix(node);
    if (node.mesh >= 0) {
      if (node.mesh >= int(model.meshes.size())) throw AssetError(path + ": bad mesh reference");
      for (const auto& prim : model.meshes[node.mesh].primitives) {
        if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
        auto it = prim.attributes.find("POSITION");
        if (it == prim.attributes.end()) throw AssetError(path + ": primitive without POSITION");
        const auto& pacc = AccessorAt(model, it->second, "POSITION", path);
        if (pacc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || pacc.type != TINYGLTF_TYPE_VEC3)
          throw AssetError(path + ": POSITION must be float VEC3");
        const size_t prim_triangles =
            (prim.indices >= 0 && prim.indices < int(model.accessors.size())
                 ? model.accessors[size_t(prim.indices)].count
                 : pacc.count) /
            3;
        if (out.triangles.size() + prim_triangles > kMaxTriangles)
          throw AssetError(path + ": more than " + std::to_string(kMaxTriangles) + " triangles");
        size_t stride;
        const unsigned char* p = AccessorData(model, pacc, 12, &stride, path);
        TriangleMesh m;
        for (size_t i = 0; i < pacc.count; ++i) {
          float xyz[3];
          std::memcpy(xyz, p + i * stride, 12);
          const Eigen::Vector4d v = world * Eigen::Vector4d(xyz[0], xyz[1], xyz[2], 1);
          m.vertices.emplace_back(float(v.x()), float(v.y()), float(v.z()));
        }
        const std::vector<int> idx = PrimitiveIndices(model, prim, pacc.count, path);
        for (size_t i = 0; i + 2 < idx.size(); i += 3)
          m.triangles.emplace_back(idx[i], idx[i + 1], idx[i + 2]);
        out.Append(m);
        if (out.triangles.size() > kMaxTriangles)
          throw AssetError(path + ": more than " + std::to_string(kMaxTriangles) + " triangles");
      }
    }
    for (int c : node.children) visit(c, world, depth + 1);
  };
  int scene = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (!model.scenes.empty()) {
    if (scene >= int(model.scenes.size())) throw AssetError(path + ": bad default scene");
    for (int n : model.scenes[scene].nodes) visit(n, Eigen::Matrix4d::Identity(), 0);
  } else {
    for (int n = 0; n < int(model.nodes.size()); ++n) visit(n, Eigen::Matrix4d::Identity(), 0);
  }
  if (out.triangles.empty()) throw AssetError(path + ": no triangles in the default scene");
  return out;
}

void SaveGltfMesh(const TriangleMesh& mesh, const std::string& path, const Eigen::Vector3d& t,
                  double scale) {
  tinygltf::Model model;
  tinygltf::Buffer buffer;
  const size_t vbytes = mesh.vertices.size() * 12, ibytes = mesh.triangles.size() * 12;
  buffer.data.resize(vbytes + ibytes);
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    std::memcpy(buffer.data.data() + 12 * i, mesh.vertices[i].data(), 12);
    lo = lo.cwiseMin(mesh.vertices[i]);
    hi = hi.cwiseMax(mesh.vertices[i]);
  }
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const uint32_t tri[3] = {uint32_t(mesh.triangles[i][0]), uint32_t(mesh.triangles[i][1]),
                             uint32_t(mesh.triangles[i][2])};
    std::memcpy(buffer.data.data() + vbytes + 12 * i, tri, 12);
  }
  model.buffers.push_back(buffer);
  tinygltf::BufferView vv, iv;
  vv.buffer = 0, vv.byteOffset = 0, vv.byteLength = vbytes,
  vv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
  iv.buffer = 0, iv.byteOffset = vbytes, iv.byteLength = ibytes,
  iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
  model.bufferViews = {vv, iv};
  tinygltf::Accessor va, ia;
  va.bufferView = 0, va.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT,
  va.count = mesh.vertices.size();
  va.type = TINYGLTF_TYPE_VEC3, va.minValues = {lo.x(), lo.y(), lo.z()},
  va.maxValues = {hi.x(), hi.y(), hi.z()};
  ia.bufferView = 1, ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT,
  ia.count = mesh.triangles.size() * 3;
  ia.type = TINYGLTF_TYPE_SCALAR;
  model.accessors = {va, ia};
  tinygltf::Primitive prim;
  prim.attributes["POSITION"] = 0;
  prim.indices = 1;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh m;
  m.primitives.push_back(prim);
  model.meshes.push_back(m);
  tinygltf::Node node;
  node.mesh = 0;
  node.translation = {t.x(), t.y(), t.z()};
  node.scale = {scale, scale, scale};
  model.nodes.push_back(node);
  tinygltf::Scene scene;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  WriteModel(model, path, IsBinary(path));
}

SkinnedMesh LoadSkinnedGltf(const std::string& path, std::vector<std::string>* files) {
  const tinygltf::Model model = ReadModel(path, files);
  // The first node (depth first, default scene) with both a mesh and a skin.
  std::vector<int> parent_of(model.nodes.size(), -1);
  for (size_t n = 0; n < model.nodes.size(); ++n)
    for (int c : model.nodes[n].children) {
      if (c < 0 || c >= int(model.nodes.size()) || parent_of[c] >= 0)
        throw AssetError(path + ": bad node hierarchy");
      parent_of[c] = int(n);
    }
  int skinned = -1;
  for (size_t n = 0; n < model.nodes.size() && skinned < 0; ++n)
    if (model.nodes[n].mesh >= 0 && model.nodes[n].skin >= 0) skinned = int(n);
  if (skinned < 0) throw AssetError(path + ": no skinned mesh (a node with both mesh and skin)");
  const tinygltf::Node& node = model.nodes[skinned];
  if (node.mesh >= int(model.meshes.size()) || node.skin >= int(model.skins.size()))
    throw AssetError(path + ": bad mesh or skin reference");
  const tinygltf::Skin& skin = model.skins[node.skin];
  SkinnedMesh out;
  const size_t nj = skin.joints.size();
  if (nj == 0 || nj > 65535) throw AssetError(path + ": skin without joints");
  // Order the joints parents-first (skins may list them in any order).
  std::vector<int> order;  // skin joint indices
  std::vector<int> node_to_joint(model.nodes.size(), -1);
  for (size_t j = 0; j < nj; ++j) {
    const int n = skin.joints[j];
    if (n < 0 || n >= int(model.nodes.size()) || node_to_joint[n] >= 0)
      throw AssetError(path + ": bad skin joint");
    node_to_joint[n] = int(j);
  }
  std::vector<int> depth(nj, 0);
  for (size_t j = 0; j < nj; ++j)
    for (int n = parent_of[skin.joints[j]], guard = 0; n >= 0; n = parent_of[n], ++guard) {
      if (guard > 1000) throw AssetError(path + ": cyclic node hierarchy");
      if (node_to_joint[n] >= 0) ++depth[j];
    }
  for (size_t j = 0; j < nj; ++j) order.push_back(int(j));
  // Keep the skin's order if it already lists parents first; else sort by depth.
  bool parents_first = true;
  for (size_t j = 0; j < nj; ++j) {
    int a = parent_of[skin.joints[j]];
    while (a >= 0 && node_to_joint[a] < 0) a = parent_of[a];
    parents_first = parents_first && (a < 0 || node_to_joint[a] < int(j));
  }
  if (!parents_first)
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return depth[a] < depth[b]; });
  std::vector<int> new_index(nj);
  for (size_t k = 0; k < nj; ++k) new_index[order[k]] = int(k);
  // Inverse bind matrices (identity if absent).
  std::vector<Eigen::Matrix4d> ibm(nj, Eigen::Matrix4d::Identity());
  if (skin.inverseBindMatrices >= 0) {
    const auto& acc = AccessorAt(model, skin.inverseBindMatrices, "inverseBindMatrices", path);
    if (acc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || acc.type != TINYGLTF_TYPE_MAT4 ||
        acc.count < nj)
      throw AssetError(path + ": inverseBindMatrices must be float MAT4, one per joint");
    size_t stride;
    const unsigned char* p = AccessorData(model, acc, 64, &stride, path);
    for (size_t j = 0; j < nj; ++j) {
      float m[16];
      std::memcpy(m, p + j * stride, 64);
      for (int i = 0; i < 16; ++i) ibm[j](i % 4, i / 4) = m[i];
    }
  }
  for (int j : order) {
    const int n = skin.joints[j];
    out.joint_names.push_back(model.nodes[n].name);
    // Parent: the nearest ancestor that is a joint; the local pose composes the non-joint nodes
    // between.
    Eigen::Matrix4d local = NodeMatrix(model.nodes[n]);
    int a = parent_of[n];
    while (a >= 0 && node_to_joint[a] < 0)
      local = NodeMatrix(model.nodes[a]) * local, a = parent_of[a];
    out.parent.push_back(a >= 0 ? new_index[node_to_joint[a]] : -1);
    out.bind_local.emplace_back(Eigen::Isometry3d(local));
    out.inverse_bind.emplace_back(Eigen::Isometry3d(ibm[j]));
  }
  for (const auto& prim : model.meshes[node.mesh].primitives) {
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
    auto attr = [&](const char* name) {
      auto it = prim.attributes.find(name);
      if (it == prim.attributes.end())
        throw AssetError(path + ": skinned primitive without " + name);
      return &AccessorAt(model, it->second, name, path);
    };
    const auto* pacc = attr("POSITION");
    const auto* jacc = attr("JOINTS_0");
    const auto* wacc = attr("WEIGHTS_0");
    if (pacc->componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || pacc->type != TINYGLTF_TYPE_VEC3)
      throw AssetError(path + ": POSITION must be float VEC3");
    if (jacc->type != TINYGLTF_TYPE_VEC4 || wacc->type != TINYGLTF_TYPE_VEC4 ||
        jacc->count != pacc->count || wacc->count != pacc->count)
      throw AssetError(path + ": JOINTS_0 / WEIGHTS_0 must be VEC4, one per vertex");
    const size_t jes = jacc->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                       : jacc->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                                                                                       : 0;
    const size_t wes = wacc->componentType == TINYGLTF_COMPONENT_TYPE_FLOAT            ? 4
                       : wacc->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                       : wacc->componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE  ? 1
                                                                                       : 0;
    if (!jes || !wes) throw AssetError(path + ": unsupported JOINTS_0 or WEIGHTS_0 component type");
    size_t ps, js, ws;
    const unsigned char* p = AccessorData(model, *pacc, 12, &ps, path);
    const unsigned char* jd = AccessorData(model, *jacc, 4 * jes, &js, path);
    const unsigned char* wd = AccessorData(model, *wacc, 4 * wes, &ws, path);
    const int base = int(out.bind.vertices.size());
    for (size_t i = 0; i < pacc->count; ++i) {
      float xyz[3];
      std::memcpy(xyz, p + i * ps, 12);
      out.bind.vertices.emplace_back(xyz[0], xyz[1], xyz[2]);
      std::array<uint16_t, 4> jv{};
      std::array<float, 4> wv{};
      float sum = 0;
      for (int k = 0; k < 4; ++k) {
        uint32_t ji = 0;
        std::memcpy(&ji, jd + i * js + k * jes, jes);
        if (wes == 4)
          std::memcpy(&wv[k], wd + i * ws + 4 * k, 4);
        else {
          uint32_t q = 0;
          std::memcpy(&q, wd + i * ws + k * wes, wes);
          wv[k] = float(q) / (wes == 2 ? 65535.f : 255.f);
        }
        if (wv[k] > 0 && ji >= nj)
          throw AssetError(path +
                           ": a vertex weight names a joint past the skin's (corrupt file?)");
        jv[k] = wv[k] > 0 ? uint16_t(new_index[ji]) : 0;
        sum += wv[k];
      }
      if (!(sum > 0)) throw AssetError(path + ": a vertex has no skin weight");
      for (float& w : wv) w /= sum;  // glTF asks for sums of 1; normalize rounding
      out.joints.push_back(jv);
      out.weights.push_back(wv);
    }
    const std::vector<int> idx = PrimitiveIndices(model, prim, pacc->count, path);
    for (size_t i = 0; i + 2 < idx.size(); i += 3)
      out.bind.triangles.emplace_back(base + idx[i], base + idx[i + 1], base + idx[i + 2]);
  }
  if (out.bind.triangles.empty()) throw AssetError(path + ": the skinned mesh has no triangles");
  const std::string err = out.Validate();
  if (!err.empty()) throw AssetError(path + ": " + err);
  return out;
}

void SaveSkinnedGltf(const SkinnedMesh& mesh, const std::string& path) {
  SaveSkinnedGltf(mesh, path, IsBinary(path));
}

void SaveSkinnedGltf(const SkinnedMesh& mesh, const std::string& path, bool binary) {
  const std::string err = mesh.Validate();
  if (!err.empty()) throw AssetError(path + ": cannot write an invalid skinned mesh: " + err);
  tinygltf::Model model;
  const size_t nv = mesh.bind.vertices.size(), nj = mesh.joint_names.size();
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
  for (const auto& v : mesh.bind.vertices) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  // Influences as glTF wants them (no duplicate joints, unused slots 0 with
  // weight 0, float32 sums of 1), whatever form the caller's are in.
  std::vector<std::array<uint16_t, 4>> joints = mesh.joints;
  std::vector<std::array<float, 4>> weights = mesh.weights;
  for (size_t i = 0; i < nv; ++i) NormalizeInfluences(joints[i], weights[i]);
  const int pv = AddView(model, mesh.bind.vertices.data(), nv * 12, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int jv = AddView(model, joints.data(), nv * 8, TINYGLTF_TARGET_ARRAY_BUFFER);
  const int wv = AddView(model, weights.data(), nv * 16, TINYGLTF_TARGET_ARRAY_BUFFER);
  std::vector<uint32_t> idx;
  for (const auto& t : mesh.bind.triangles)
    idx.insert(idx.end(), {uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
  const int iv = AddView(model, idx.data(), idx.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  std::vector<float> ibm(16 * nj);
  for (size_t j = 0; j < nj; ++j)
    for (int i = 0; i < 16; ++i)
      ibm[16 * j + i] = float(mesh.inverse_bind[j].matrix()(i % 4, i / 4));
  const int bv = AddView(model, ibm.data(), ibm.size() * 4, 0);
  const int pa = AddAccessor(model, pv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, nv);
  model.accessors[pa].minValues = {lo.x(), lo.y(), lo.z()},
  model.accessors[pa].maxValues = {hi.x(), hi.y(), hi.z()};
  const int ja =
      AddAccessor(model, jv, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT, TINYGLTF_TYPE_VEC4, nv);
  const int wa = AddAccessor(model, wv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC4, nv);
  const int ia = AddAccessor(model, iv, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR,
                             idx.size());
  const int ba = AddAccessor(model, bv, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_MAT4, nj);
  tinygltf::Primitive prim;
  prim.attributes = {{"POSITION", pa}, {"JOINTS_0", ja}, {"WEIGHTS_0", wa}};
  prim.indices = ia;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  tinygltf::Mesh m;
  m.primitives.push_back(prim);
  model.meshes.push_back(m);
  // Node 0: the skinned mesh; nodes 1..nj: the joints, in skin order.
  tinygltf::Node mesh_node;
  mesh_node.name = "hand_mesh";
  mesh_node.mesh = 0, mesh_node.skin = 0;
  model.nodes.push_back(mesh_node);
  tinygltf::Skin skin;
  skin.inverseBindMatrices = ba;
  tinygltf::Scene scene;
  scene.nodes = {0};
  for (size_t j = 0; j < nj; ++j) {
    tinygltf::Node n;
    n.name = mesh.joint_names[j];
    const Eigen::Vector3d t = mesh.bind_local[j].translation();
    n.rotation = GltfRotation(mesh.bind_local[j].linear());
    n.translation = {t.x(), t.y(), t.z()};
    model.nodes.push_back(n);
    skin.joints.push_back(int(j) + 1);
    if (mesh.parent[j] < 0)
      scene.nodes.push_back(int(j) + 1);
    else
      model.nodes[mesh.parent[j] + 1].children.push_back(int(j) + 1);
  }
  skin.skeleton = -1;
  model.skins.push_back(skin);
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  WriteModel(model, path, binary);
}

}  // namespace procamsim
