#include "sim/raytracer.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <stdexcept>

#include <embree3/rtcore.h>

namespace procamsim {

CameraRays CameraRays::For(const CameraIntrinsics& k, double offset_u, double offset_v) {
  CameraRays r;
  r.width = k.width, r.height = k.height;
  const size_t n = size_t(k.width) * k.height;
  r.dx.resize(n), r.dy.resize(n), r.dz.resize(n);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      const Eigen::Vector3d d = k.Unproject({u + offset_u, v + offset_v}).normalized();
      const size_t i = size_t(v) * k.width + u;
      r.dx[i] = float(d.x()), r.dy[i] = float(d.y()), r.dz[i] = float(d.z());
    }
  return r;
}

void HitBuffer::Resize(int w, int h, bool with_visibility, bool with_normals) {
  width = w, height = h;
  const size_t n = size_t(w) * h;
  // No clearing: a cast writes every pixel, hit or miss.
  distance_m.resize(n);
  planar_z_m.resize(n);
  cos_incidence.resize(n);
  object_index.resize(n);
  object_id.resize(n);
  if (with_visibility) visible.resize(n); else visible.clear();
  for (auto* c : {&nx, &ny, &nz})
    if (with_normals) c->resize(n); else c->clear();
}

struct RayTracer::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<uint16_t> geom_to_object;  // geomID -> index in Scene::objects
  std::vector<uint16_t> object_ids;      // Scene::objects[i].id
};

namespace {
// Embree errors here are programmer bugs (bad buffers, bad flags): abort loudly.
void ErrorFunction(void*, RTCError code, const char* str) {
  std::fprintf(stderr, "embree error %d: %s\n", int(code), str ? str : "");
  std::abort();
}
}  // namespace

RayTracer::RayTracer(const Scene& scene) : scene_(scene), impl_(std::make_unique<Impl>()) {
  impl_->device = rtcNewDevice("threads=1");  // BVH build single-threaded: deterministic and cheap for our scenes
  if (!impl_->device) throw std::runtime_error("cannot create Embree device");
  rtcSetDeviceErrorFunction(impl_->device, ErrorFunction, nullptr);
  impl_->scene = rtcNewScene(impl_->device);
  rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
  // Watertight traversal: without it primary rays leak through the shared
  // edges of adjacent triangles (seen: 34 pixels of a frontal wall hit its back face).
  rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_ROBUST);
  for (size_t oi = 0; oi < scene_.objects.size(); ++oi) {
    const SceneObject& o = scene_.objects[oi];
    impl_->object_ids.push_back(uint16_t(o.id));
    RTCGeometry g;
    if (o.type == ShapeType::kSphere) {
      g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_SPHERE_POINT);
      float* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, 1));
      const Eigen::Vector3d c = o.world_from_object.translation();
      v[0] = float(c.x()), v[1] = float(c.y()), v[2] = float(c.z()), v[3] = float(o.radius_m);
    } else {
      const TriangleMesh m = o.WorldTriangles();
      g = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_TRIANGLE);
      float* v = static_cast<float*>(
          rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, m.vertices.size()));
      for (size_t i = 0; i < m.vertices.size(); ++i)
        v[3 * i] = m.vertices[i].x(), v[3 * i + 1] = m.vertices[i].y(), v[3 * i + 2] = m.vertices[i].z();
      unsigned* idx = static_cast<unsigned*>(
          rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, m.triangles.size()));
      for (size_t i = 0; i < m.triangles.size(); ++i)
        for (int j = 0; j < 3; ++j) idx[3 * i + j] = unsigned(m.triangles[i][j]);
    }
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(impl_->scene, g);
    rtcReleaseGeometry(g);
    if (impl_->geom_to_object.size() <= id) impl_->geom_to_object.resize(id + 1);
    impl_->geom_to_object[id] = uint16_t(oi);
  }
  rtcCommitScene(impl_->scene);
}

RayTracer::~RayTracer() {
  if (impl_->scene) rtcReleaseScene(impl_->scene);
  if (impl_->device) rtcReleaseDevice(impl_->device);
}

namespace {

constexpr int kTile = 8;
// Shadow rays stop this far short of the hit point so they do not find the
// surface they are aimed at.
constexpr float kShadowEpsilonM = 2e-4f;

struct CastContext {
  RTCScene scene;
  const CameraRays* rays;
  Eigen::Matrix3f R;
  Eigen::Vector3f origin;
  const Eigen::Vector3d* vis_point;
  HitBuffer* out;
  const std::vector<uint16_t>* geom_to_object;
  const std::vector<uint16_t>* object_ids;
};

// d_world is the unit ray direction in world, dz_cam its camera-frame z.
inline void StoreHit(const CastContext& c, size_t p, float t, float dwx, float dwy, float dwz, float dz_cam, float ngx,
                     float ngy, float ngz, unsigned geom) {
  HitBuffer& o = *c.out;
  const float nn2 = ngx * ngx + ngy * ngy + ngz * ngz;
  o.distance_m[p] = t;
  o.planar_z_m[p] = t * dz_cam;
  const float inv_n = nn2 > 0 ? 1.f / std::sqrt(nn2) : 0.f;
  const float cosine = (ngx * dwx + ngy * dwy + ngz * dwz) * inv_n;
  o.cos_incidence[p] = std::abs(cosine);
  if (!o.nx.empty()) {
    const float s = cosine > 0 ? -inv_n : inv_n;  // face the ray
    o.nx[p] = ngx * s, o.ny[p] = ngy * s, o.nz[p] = ngz * s;
  }
  const uint16_t oi = (*c.geom_to_object)[geom];
  o.object_index[p] = oi;
  o.object_id[p] = (*c.object_ids)[oi];
}

inline void StoreMiss(const CastContext& c, size_t p) {
  HitBuffer& o = *c.out;
  o.distance_m[p] = 0.f;
  o.planar_z_m[p] = 0.f;
  o.cos_incidence[p] = 0.f;
  o.object_index[p] = 0;
  o.object_id[p] = 0;
  if (c.vis_point) o.visible[p] = 0;
  if (!o.nx.empty()) o.nx[p] = o.ny[p] = o.nz[p] = 0.f;
}

// One 4x4 block at (x0, y0) as a 16-wide packet (primary, then shadow).
void CastBlock16(const CastContext& c, int x0, int y0) {
  const int W = c.rays->width, H = c.rays->height;
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 rh;
  size_t pix[16];
  float dz_cam[16];
  for (int i = 0; i < 16; ++i) {
    const int u = x0 + (i & 3), v = y0 + (i >> 2);
    valid[i] = (u < W && v < H) ? -1 : 0;
    pix[i] = valid[i] ? size_t(v) * W + u : 0;
    const float x = c.rays->dx[pix[i]], y = c.rays->dy[pix[i]], z = c.rays->dz[pix[i]];
    dz_cam[i] = z;
    rh.ray.org_x[i] = c.origin.x(), rh.ray.org_y[i] = c.origin.y(), rh.ray.org_z[i] = c.origin.z();
    rh.ray.dir_x[i] = c.R(0, 0) * x + c.R(0, 1) * y + c.R(0, 2) * z;
    rh.ray.dir_y[i] = c.R(1, 0) * x + c.R(1, 1) * y + c.R(1, 2) * z;
    rh.ray.dir_z[i] = c.R(2, 0) * x + c.R(2, 1) * y + c.R(2, 2) * z;
    rh.ray.tnear[i] = 0.f;
    rh.ray.tfar[i] = std::numeric_limits<float>::infinity();
    rh.ray.time[i] = 0.f;
    rh.ray.mask[i] = 0xFFFFFFFFu;
    rh.ray.id[i] = unsigned(i);
    rh.ray.flags[i] = 0;
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, c.scene, &ctx, &rh);
  for (int i = 0; i < 16; ++i)
    if (valid[i] && rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) StoreMiss(c, pix[i]);
  if (!c.vis_point) {
    for (int i = 0; i < 16; ++i)
      if (valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID)
        StoreHit(c, pix[i], rh.ray.tfar[i], rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i], dz_cam[i],
                 rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i], rh.hit.geomID[i]);
    return;
  }
  alignas(64) int svalid[16];
  alignas(64) RTCRay16 sr;
  const Eigen::Vector3f e = c.vis_point->cast<float>();
  for (int i = 0; i < 16; ++i) {
    const bool hit = valid[i] && rh.hit.geomID[i] != RTC_INVALID_GEOMETRY_ID;
    svalid[i] = hit ? -1 : 0;
    if (hit)
      StoreHit(c, pix[i], rh.ray.tfar[i], rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i], dz_cam[i], rh.hit.Ng_x[i],
               rh.hit.Ng_y[i], rh.hit.Ng_z[i], rh.hit.geomID[i]);
    const float t = rh.ray.tfar[i];
    const Eigen::Vector3f p = c.origin + t * Eigen::Vector3f(rh.ray.dir_x[i], rh.ray.dir_y[i], rh.ray.dir_z[i]);
    const Eigen::Vector3f d = hit ? Eigen::Vector3f(p - e) : Eigen::Vector3f(0, 0, 1);
    const float len = d.norm();
    sr.org_x[i] = e.x(), sr.org_y[i] = e.y(), sr.org_z[i] = e.z();
    sr.dir_x[i] = d.x(), sr.dir_y[i] = d.y(), sr.dir_z[i] = d.z();
    sr.tnear[i] = 0.f;
    sr.tfar[i] = hit ? std::max(0.f, 1.f - kShadowEpsilonM / len) : 0.f;
    sr.time[i] = 0.f;
    sr.mask[i] = 0xFFFFFFFFu;
    sr.id[i] = unsigned(i);
    sr.flags[i] = 0;
  }
  rtcOccluded16(svalid, c.scene, &ctx, &sr);
  for (int i = 0; i < 16; ++i)
    if (svalid[i]) c.out->visible[pix[i]] = sr.tfar[i] >= 0.f ? 1 : 0;  // occluded rays get tfar = -inf
}

// A single ray from `o` along `d`, unbounded, nothing hit yet.
RTCRayHit SingleRay(const Eigen::Vector3f& o, const Eigen::Vector3f& d) {
  RTCRayHit rh;
  rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
  rh.ray.dir_x = d.x(), rh.ray.dir_y = d.y(), rh.ray.dir_z = d.z();
  rh.ray.tnear = 0.f;
  rh.ray.tfar = std::numeric_limits<float>::infinity();
  rh.ray.time = 0.f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  return rh;
}

void CastPixelSingle(const CastContext& c, int x, int y) {
  const size_t p = size_t(y) * c.rays->width + x;
  const Eigen::Vector3f d = c.R * Eigen::Vector3f(c.rays->dx[p], c.rays->dy[p], c.rays->dz[p]);
  RTCRayHit rh = SingleRay(c.origin, d);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(c.scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return StoreMiss(c, p);
  StoreHit(c, p, rh.ray.tfar, d.x(), d.y(), d.z(), c.rays->dz[p], rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z, rh.hit.geomID);
  if (!c.vis_point) return;
  const Eigen::Vector3f e = c.vis_point->cast<float>();
  const Eigen::Vector3f hitp = c.origin + rh.ray.tfar * d;
  const Eigen::Vector3f sd = hitp - e;
  RTCRay sr = SingleRay(e, sd).ray;
  sr.tfar = std::max(0.f, 1.f - kShadowEpsilonM / sd.norm());
  rtcOccluded1(c.scene, &ctx, &sr);
  c.out->visible[p] = sr.tfar >= 0.f ? 1 : 0;
}

}  // namespace

bool RayTracer::Intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, Hit* hit) const {
  const Eigen::Vector3d d = direction.normalized();
  RTCRayHit rh = SingleRay(origin.cast<float>(), d.cast<float>());
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(impl_->scene, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  hit->distance_m = rh.ray.tfar;
  hit->object_id = impl_->object_ids[impl_->geom_to_object[rh.hit.geomID]];
  Eigen::Vector3d n(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  n.normalize();
  hit->normal_world = n.dot(d) > 0 ? -n : n;
  return true;
}

void RayTracer::CastCamera(const CameraRays& rays, const Rigid3& world_from_camera,
                           const Eigen::Vector3d* visibility_point_in_world, ThreadPool& pool, HitBuffer* out,
                           CastMode mode, bool with_normals) const {
  out->Resize(rays.width, rays.height, visibility_point_in_world != nullptr, with_normals);
  CastContext c{impl_->scene,
                &rays,
                world_from_camera.linear().cast<float>(),
                world_from_camera.translation().cast<float>(),
                visibility_point_in_world,
                out,
                &impl_->geom_to_object,
                &impl_->object_ids};
  const int tiles_x = (rays.width + kTile - 1) / kTile, tiles_y = (rays.height + kTile - 1) / kTile;
  // A work item is a strip of tiles wide enough that two threads never write
  // the same cache line of the output (which costs more than the rays).
  const int strip = std::max(1, std::min(tiles_x, 8));
  const int strips_x = (tiles_x + strip - 1) / strip;
  pool.ParallelFor(strips_x * tiles_y, [&](int item) {
    const int ty = (item / strips_x) * kTile;
    const int first = (item % strips_x) * strip;
    for (int t = first; t < std::min(first + strip, tiles_x); ++t) {
      const int tx = t * kTile;
      if (mode == CastMode::kPackets16) {
        for (int by = 0; by < kTile; by += 4)
          for (int bx = 0; bx < kTile; bx += 4) CastBlock16(c, tx + bx, ty + by);
      } else {
        for (int y = ty; y < std::min(ty + kTile, rays.height); ++y)
          for (int x = tx; x < std::min(tx + kTile, rays.width); ++x) CastPixelSingle(c, x, y);
      }
    }
  });
}

}  // namespace procamsim
