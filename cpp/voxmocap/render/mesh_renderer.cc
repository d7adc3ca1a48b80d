#include "voxmocap/render/mesh_renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "voxmocap/core/check.h"

namespace voxmocap {

void ValidateMesh(const MeshView& m) {
  VOXMOCAP_CHECK(m.num_vertices > 0 && m.vertices_m, "mesh: no vertices");
  VOXMOCAP_CHECK(m.num_faces > 0 && m.faces, "mesh: no faces");
  for (int i = 0; i < 3 * m.num_vertices; ++i) {
    VOXMOCAP_CHECK(std::isfinite(m.vertices_m[i]), "mesh: vertex " << i / 3 << " is not finite");
  }
  for (int i = 0; i < 3 * m.num_faces; ++i) {
    VOXMOCAP_CHECK(m.faces[i] >= 0 && m.faces[i] < m.num_vertices,
                   "mesh: face " << i / 3 << " refers to vertex " << m.faces[i] << " of " << m.num_vertices);
  }
}

namespace {

constexpr double kNearM = 0.05;

struct Projected {
  double u, v, inv_z;  // image position and 1/depth
  bool valid;
};

}  // namespace

RenderedImages RenderMeshes(const Sensor& sensor, const std::vector<MeshView>& meshes,
                            const uint16_t* background_depth_mm, const uint8_t* background_ids,
                            double max_range_m) {
  const Intrinsics& k = sensor.intrinsics;
  VOXMOCAP_CHECK(max_range_m > 0 && max_range_m < 65.5, "render: max_range_m must be in (0, 65.5)");
  for (const MeshView& m : meshes) ValidateMesh(m);
  const int w = k.width, h = k.height;
  const size_t pixels = static_cast<size_t>(w) * h;
  RenderedImages out;
  out.width = w;
  out.height = h;
  out.parts.assign(pixels, 0);
  if (background_depth_mm) {
    out.depth_mm.assign(background_depth_mm, background_depth_mm + pixels);
  } else {
    out.depth_mm.assign(pixels, 0);
  }
  if (background_ids) {
    out.object_ids.assign(background_ids, background_ids + pixels);
  } else {
    out.object_ids.assign(pixels, 0);
  }
  // The meshes' z-buffer holds 1/z (larger is nearer; 1/z interpolates linearly on the
  // screen). The background stays in millimetres and is compared pixel by pixel, so only
  // the pixels the meshes cover cost anything beyond two copies.
  std::vector<float> inv_z(pixels, 0.0f);
  const float min_inv_z = static_cast<float>(1.0 / max_range_m);
  int touched_x0 = w, touched_x1 = -1, touched_y0 = h, touched_y1 = -1;

  const Eigen::Matrix4d cfw = sensor.CameraFromWorld();
  const Eigen::Matrix3f r = cfw.block<3, 3>(0, 0).cast<float>();
  const Eigen::Vector3f t = cfw.block<3, 1>(0, 3).cast<float>();
  const bool distorted = k.HasDistortion();
  std::vector<Projected> proj;

  for (const MeshView& mesh : meshes) {
    proj.resize(mesh.num_vertices);
    for (int i = 0; i < mesh.num_vertices; ++i) {
      const Eigen::Vector3f p = r * Eigen::Map<const Eigen::Vector3f>(mesh.vertices_m + 3 * i) + t;
      if (p.z() < kNearM) {
        proj[i] = {0, 0, 0, false};
        continue;
      }
      Eigen::Vector2d uv;
      if (distorted) {
        uv = k.Project(p.cast<double>());
      } else {
        uv = {k.fx * p.x() / p.z() + k.cx, k.fy * p.y() / p.z() + k.cy};
      }
      proj[i] = {uv.x(), uv.y(), 1.0 / p.z(), true};
    }
    for (int f = 0; f < mesh.num_faces; ++f) {
      const int32_t* tri = mesh.faces + 3 * f;
      const Projected& a = proj[tri[0]];
      const Projected& b = proj[tri[1]];
      const Projected& c = proj[tri[2]];
      if (!a.valid || !b.valid || !c.valid) continue;
      const double area = (b.u - a.u) * (c.v - a.v) - (b.v - a.v) * (c.u - a.u);
      if (area == 0) continue;
      const int x0 = std::max(0, static_cast<int>(std::ceil(std::min({a.u, b.u, c.u}))));
      const int x1 = std::min(w - 1, static_cast<int>(std::floor(std::max({a.u, b.u, c.u}))));
      const int y0 = std::max(0, static_cast<int>(std::ceil(std::min({a.v, b.v, c.v}))));
      const int y1 = std::min(h - 1, static_cast<int>(std::floor(std::max({a.v, b.v, c.v}))));
      if (x0 > x1 || y0 > y1) continue;
      const double inv_area = 1.0 / area;
      const uint8_t part = mesh.face_parts ? mesh.face_parts[f] : 0;
      for (int y = y0; y <= y1; ++y) {
        for (int x = x0; x <= x1; ++x) {
          // Barycentric weights of the pixel centre (x, y); both windings are accepted.
          const double wa = ((b.u - x) * (c.v - y) - (b.v - y) * (c.u - x)) * inv_area;
          const double wb = ((c.u - x) * (a.v - y) - (c.v - y) * (a.u - x)) * inv_area;
          const double wc = 1.0 - wa - wb;
          if (wa < 0 || wb < 0 || wc < 0) continue;
          const float iz = static_cast<float>(wa * a.inv_z + wb * b.inv_z + wc * c.inv_z);
          const size_t i = static_cast<size_t>(y) * w + x;
          if (iz <= inv_z[i] || iz < min_inv_z) continue;
          const uint16_t bg = out.depth_mm[i];
          // Behind the background surface: hidden (a body half inside a wall).
          if (inv_z[i] == 0.0f && bg != 0 && iz * bg < 1000.0f) continue;
          inv_z[i] = iz;
          out.parts[i] = part;
          out.object_ids[i] = mesh.object_id;
          touched_x0 = std::min(touched_x0, x);
          touched_x1 = std::max(touched_x1, x);
          touched_y0 = std::min(touched_y0, y);
          touched_y1 = std::max(touched_y1, y);
        }
      }
    }
  }

  for (int y = touched_y0; y <= touched_y1; ++y) {
    for (int x = touched_x0; x <= touched_x1; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (inv_z[i] > 0) out.depth_mm[i] = static_cast<uint16_t>(std::min(65535.0f, std::round(1000.0f / inv_z[i])));
    }
  }
  return out;
}

std::vector<RenderedImages> RenderMeshesRig(const Rig& rig, const std::vector<MeshView>& meshes,
                                            const std::vector<const uint16_t*>& background_depth_mm,
                                            const std::vector<const uint8_t*>& background_ids, double max_range_m) {
  const int n = static_cast<int>(rig.sensors.size());
  VOXMOCAP_CHECK(background_depth_mm.size() == rig.sensors.size() && background_ids.size() == rig.sensors.size(),
                 "render_rig: one background per sensor");
  for (const MeshView& m : meshes) ValidateMesh(m);
  std::vector<RenderedImages> out(n);
  std::vector<std::string> errors(n);
  // One sensor a thread: a whole image is enough work to be worth a core.
#pragma omp parallel for schedule(dynamic, 1)
  for (int s = 0; s < n; ++s) {
    try {
      out[s] = RenderMeshes(rig.sensors[s], meshes, background_depth_mm[s], background_ids[s], max_range_m);
    } catch (const std::exception& e) {
      errors[s] = e.what();
    }
  }
  for (const auto& e : errors) VOXMOCAP_CHECK(e.empty(), e);
  return out;
}

}  // namespace voxmocap
