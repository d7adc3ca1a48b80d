#include "voxmocap/render/mesh_renderer.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "test_scenes.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap {
namespace {

struct Mesh {
  std::vector<float> vertices;
  std::vector<int32_t> faces;
  std::vector<uint8_t> parts;
  MeshView View(uint8_t id) const {
    return {vertices.data(), static_cast<int>(vertices.size() / 3), faces.data(), static_cast<int>(faces.size() / 3),
            parts.data(), id};
  }
};

// A closed box mesh: 8 corners, 12 triangles; face parts number the six sides 1..6.
Mesh BoxMesh(const Eigen::Vector3d& centre, const Eigen::Vector3d& half, const Eigen::Matrix3d& rot) {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d corner((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                                 (i & 4) ? half.z() : -half.z());
    const Eigen::Vector3d p = centre + rot * corner;
    m.vertices.insert(m.vertices.end(), {float(p.x()), float(p.y()), float(p.z())});
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  for (int q = 0; q < 6; ++q) {
    m.faces.insert(m.faces.end(), {quads[q][0], quads[q][1], quads[q][2], quads[q][0], quads[q][2], quads[q][3]});
    m.parts.insert(m.parts.end(), {uint8_t(q + 1), uint8_t(q + 1)});
  }
  return m;
}

TEST(MeshRenderer, BoxMatchesTheRayCastBox) {
  const Rig rig = testing::RingRig(3, 2.5, 1.4, {0, 0, 1.0});
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d centre(0.1, -0.1, 1.0), half(0.2, 0.3, 0.4);
  const Mesh mesh = BoxMesh(centre, half, rot);
  const AnalyticScene scene{{Solid::Box(centre, half, rot, 1)}};
  for (const Sensor& s : rig.sensors) {
    const RenderedImages r = RenderMeshes(s, {mesh.View(7)}, nullptr, nullptr);
    std::vector<uint16_t> d;
    std::vector<uint8_t> ids;
    scene.Render(s, 10.0, &d, &ids);
    int64_t both = 0, only_one = 0, worst = 0;
    for (size_t i = 0; i < d.size(); ++i) {
      if (d[i] && r.depth_mm[i]) {
        ++both;
        worst = std::max<int64_t>(worst, std::abs(int(d[i]) - int(r.depth_mm[i])));
        EXPECT_EQ(r.object_ids[i], 7);
        EXPECT_GE(r.parts[i], 1);
      } else if (d[i] || r.depth_mm[i]) {
        ++only_one;
      }
    }
    EXPECT_GT(both, 20000);
    EXPECT_LE(worst, 1) << "depth differs from the analytic box by more than the mm rounding";
    EXPECT_LT(only_one, 0.01 * both) << "coverage differs beyond the silhouette edge";
  }
}

TEST(MeshRenderer, PlaneOverBackgroundAndNearestWins) {
  Sensor s;
  s.name = "c";
  s.world_from_camera = testing::LookAt({0, -3, 1}, {0, 0, 1});
  // A square facing the camera at y = 0 (3 m), a smaller one in front at y = -1 (2 m).
  auto square = [](double y, double half, uint8_t part) {
    Mesh m;
    for (int i = 0; i < 4; ++i) {
      m.vertices.insert(m.vertices.end(), {float((i & 1) ? half : -half), float(y), float(1 + ((i & 2) ? half : -half))});
    }
    m.faces = {0, 1, 3, 0, 3, 2};
    m.parts = {part, part};
    return m;
  };
  const Mesh far = square(0.0, 1.0, 3), near = square(-1.0, 0.1, 4);
  std::vector<uint16_t> bg(640 * 480, 5000);
  std::vector<uint8_t> bg_ids(640 * 480, 200);
  // The nearer square wins whichever order the meshes come in.
  for (int order = 0; order < 2; ++order) {
    const auto r = order ? RenderMeshes(s, {far.View(1), near.View(2)}, bg.data(), bg_ids.data())
                         : RenderMeshes(s, {near.View(2), far.View(1)}, bg.data(), bg_ids.data());
    EXPECT_EQ(r.depth_mm[240 * 640 + 320], 2000);
    EXPECT_EQ(r.parts[240 * 640 + 320], 4);
    EXPECT_EQ(r.object_ids[240 * 640 + 320], 2);
    EXPECT_EQ(r.depth_mm[240 * 640 + 450], 3000);
    EXPECT_EQ(r.parts[240 * 640 + 450], 3);
    EXPECT_EQ(r.depth_mm[5], 5000);
    EXPECT_EQ(r.object_ids[5], 200);
    EXPECT_EQ(r.parts[5], 0);
  }
}

TEST(MeshRenderer, RejectsBrokenMeshes) {
  Sensor s;
  s.name = "c";
  Mesh m = BoxMesh({0, 0, 2}, {0.1, 0.1, 0.1}, Eigen::Matrix3d::Identity());
  m.faces[5] = 8;
  EXPECT_THROW(RenderMeshes(s, {m.View(1)}, nullptr, nullptr), std::invalid_argument);
  m.faces[5] = 1;
  m.vertices[4] = std::nanf("");
  EXPECT_THROW(RenderMeshes(s, {m.View(1)}, nullptr, nullptr), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
