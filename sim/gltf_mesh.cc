#include "sim/gltf_mesh.h"

#include <cstring>
#include <filesystem>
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
  if (n.translation.size() == 3) a.translate(Eigen::Vector3d(n.translation[0], n.translation[1], n.translation[2]));
  if (n.rotation.size() == 4)
    a.rotate(Eigen::Quaterniond(n.rotation[3], n.rotation[0], n.rotation[1], n.rotation[2]).normalized());
  if (n.scale.size() == 3) a.scale(Eigen::Vector3d(n.scale[0], n.scale[1], n.scale[2]));
  return a.matrix();
}

const unsigned char* AccessorData(const tinygltf::Model& model, const tinygltf::Accessor& acc, size_t elem_size,
                                  size_t* stride, const std::string& path) {
  if (acc.sparse.isSparse) throw AssetError(path + ": sparse accessors are not supported");
  if (acc.bufferView < 0 || acc.bufferView >= int(model.bufferViews.size()))
    throw AssetError(path + ": accessor without a valid bufferView");
  const auto& view = model.bufferViews[acc.bufferView];
  if (view.buffer < 0 || view.buffer >= int(model.buffers.size())) throw AssetError(path + ": bufferView without a buffer");
  const auto& buf = model.buffers[view.buffer];
  *stride = view.byteStride ? view.byteStride : elem_size;
  const size_t begin = view.byteOffset + acc.byteOffset;
  const size_t need = acc.count ? begin + (acc.count - 1) * *stride + elem_size : begin;
  if (need > buf.data.size() || acc.byteOffset + (acc.count ? (acc.count - 1) * *stride + elem_size : 0) > view.byteLength)
    throw AssetError(path + ": accessor runs past the end of its buffer (corrupt file?)");
  return buf.data.data() + begin;
}

}  // namespace

TriangleMesh LoadGltfMesh(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw AssetError(path + ": no such file");
  tinygltf::Model model;
  tinygltf::TinyGLTF loader;
  std::string err, warn;
  const bool binary = path.size() >= 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &err, &warn, path)
                         : loader.LoadASCIIFromFile(&model, &err, &warn, path);
  if (!ok) {
    std::string msg = err.empty() ? "cannot read glTF" : err;
    while (!msg.empty() && (msg.back() == '\n' || msg.back() == '\r')) msg.pop_back();
    for (auto& c : msg) if (c == '\n') c = ' ';
    throw AssetError(path + ": " + msg);
  }
  TriangleMesh out;
  std::function<void(int, const Eigen::Matrix4d&, int)> visit = [&](int node_index, const Eigen::Matrix4d& parent,
                                                                     int depth) {
    if (node_index < 0 || node_index >= int(model.nodes.size()) || depth > 64)
      throw AssetError(path + ": bad node reference");
    const auto& node = model.nodes[node_index];
    const Eigen::Matrix4d world = parent * NodeMatrix(node);
    if (node.mesh >= 0) {
      if (node.mesh >= int(model.meshes.size())) throw AssetError(path + ": bad mesh reference");
      for (const auto& prim : model.meshes[node.mesh].primitives) {
        if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;
        auto it = prim.attributes.find("POSITION");
        if (it == prim.attributes.end()) throw AssetError(path + ": primitive without POSITION");
        const auto& pacc = model.accessors.at(it->second);
        if (pacc.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT || pacc.type != TINYGLTF_TYPE_VEC3)
          throw AssetError(path + ": POSITION must be float VEC3");
        size_t stride;
        const unsigned char* p = AccessorData(model, pacc, 12, &stride, path);
        TriangleMesh m;
        for (size_t i = 0; i < pacc.count; ++i) {
          float xyz[3];
          std::memcpy(xyz, p + i * stride, 12);
          const Eigen::Vector4d v = world * Eigen::Vector4d(xyz[0], xyz[1], xyz[2], 1);
          m.vertices.emplace_back(float(v.x()), float(v.y()), float(v.z()));
        }
        std::vector<int> idx;
        if (prim.indices >= 0) {
          const auto& iacc = model.accessors.at(prim.indices);
          const size_t es = iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                            : iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                            : iacc.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                                           : 0;
          if (!es) throw AssetError(path + ": unsupported index type");
          const unsigned char* q = AccessorData(model, iacc, es, &stride, path);
          for (size_t i = 0; i < iacc.count; ++i) {
            uint32_t v = 0;
            std::memcpy(&v, q + i * stride, es);
            if (v >= pacc.count) throw AssetError(path + ": index out of range (corrupt file?)");
            idx.push_back(int(v));
          }
        } else {
          for (size_t i = 0; i < pacc.count; ++i) idx.push_back(int(i));
        }
        for (size_t i = 0; i + 2 < idx.size(); i += 3) m.triangles.emplace_back(idx[i], idx[i + 1], idx[i + 2]);
        out.Append(m);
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

void SaveGltfMesh(const TriangleMesh& mesh, const std::string& path, const Eigen::Vector3d& t, double scale) {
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
    const uint32_t tri[3] = {uint32_t(mesh.triangles[i][0]), uint32_t(mesh.triangles[i][1]), uint32_t(mesh.triangles[i][2])};
    std::memcpy(buffer.data.data() + vbytes + 12 * i, tri, 12);
  }
  model.buffers.push_back(buffer);
  tinygltf::BufferView vv, iv;
  vv.buffer = 0, vv.byteOffset = 0, vv.byteLength = vbytes, vv.target = TINYGLTF_TARGET_ARRAY_BUFFER;
  iv.buffer = 0, iv.byteOffset = vbytes, iv.byteLength = ibytes, iv.target = TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER;
  model.bufferViews = {vv, iv};
  tinygltf::Accessor va, ia;
  va.bufferView = 0, va.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT, va.count = mesh.vertices.size();
  va.type = TINYGLTF_TYPE_VEC3, va.minValues = {lo.x(), lo.y(), lo.z()}, va.maxValues = {hi.x(), hi.y(), hi.z()};
  ia.bufferView = 1, ia.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, ia.count = mesh.triangles.size() * 3;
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
  model.asset.version = "2.0";
  model.asset.generator = "procamsim";
  const bool binary = path.size() >= 4 && path.compare(path.size() - 4, 4, ".glb") == 0;
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToFile(&model, path, true, true, !binary, binary))
    throw AssetError(path + ": cannot write glTF");
}

}  // namespace procamsim
