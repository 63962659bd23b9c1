#include "sim/gl_rasterizer.h"

#include <stdexcept>
#include <vector>

#include <GL/osmesa.h>
#include <GL/gl.h>

namespace procamsim {

cv::Mat1f RasterizePlanarDepth(const Scene& scene, const CameraIntrinsics& k,
                               const Rigid3& world_from_camera, double n, double f,
                               int sphere_segments) {
  if (!k.distortion.IsZero())
    throw std::invalid_argument("RasterizePlanarDepth: distortion is not supported");
  const int W = k.width, H = k.height;
  OSMesaContext ctx = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!ctx) throw std::runtime_error("OSMesaCreateContextExt failed");
  std::vector<unsigned char> color(size_t(W) * H * 4);
  if (!OSMesaMakeCurrent(ctx, color.data(), GL_UNSIGNED_BYTE, W, H)) {
    OSMesaDestroyContext(ctx);
    throw std::runtime_error("OSMesaMakeCurrent failed");
  }
  glViewport(0, 0, W, H);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_CULL_FACE);
  glClearDepth(1.0);
  glClearColor(0, 0, 0, 0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);

  // OpenCV camera (x right, y down, z forward) -> GL eye (x right, y up, z back);
  // projection maps pixel centres (u, v) exactly as CameraIntrinsics::Project.
  double P[16] = {0};  // column-major
  P[0] = 2 * k.fx / W;
  P[8] = -(2 * (k.cx + 0.5) / W - 1);
  P[5] = 2 * k.fy / H;
  P[9] = -(1 - 2 * (k.cy + 0.5) / H);
  P[10] = -(f + n) / (f - n);
  P[14] = -2 * f * n / (f - n);
  P[11] = -1;
  glMatrixMode(GL_PROJECTION);
  glLoadMatrixd(P);
  Eigen::Matrix4d V = Eigen::Matrix4d::Identity();
  V.diagonal() << 1, -1, -1, 1;
  V = V * world_from_camera.inverse().matrix();
  glMatrixMode(GL_MODELVIEW);
  glLoadMatrixd(V.data());

  for (const SceneObject& o : scene.objects) {
    SceneObject copy = o;
    if (o.type == ShapeType::kSphere) copy.segments = sphere_segments;
    const TriangleMesh m = copy.WorldTriangles();
    glBegin(GL_TRIANGLES);
    for (const auto& t : m.triangles)
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3f& v = m.vertices[t[j]];
        glVertex3d(v.x(), v.y(), v.z());
      }
    glEnd();
  }
  glFinish();
  std::vector<float> depth(size_t(W) * H);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, W, H, GL_DEPTH_COMPONENT, GL_FLOAT, depth.data());
  OSMesaDestroyContext(ctx);

  cv::Mat1f z(H, W, 0.f);
  for (int row = 0; row < H; ++row) {
    const int v = H - 1 - row;  // GL rows start at the bottom
    for (int u = 0; u < W; ++u) {
      const double d = depth[size_t(row) * W + u];
      if (d >= 1.0) continue;
      const double z_ndc = 2 * d - 1;
      z(v, u) = float(2 * f * n / ((f + n) - z_ndc * (f - n)));
    }
  }
  return z;
}

}  // namespace procamsim
