#include "voxmocap/render/analytic_scene.h"

#include <gtest/gtest.h>

#include "test_scenes.h"

namespace voxmocap {
namespace {

TEST(AnalyticScene, FrontoParallelPlaneHasConstantDepth) {
  // A camera at the origin looking along world +Y, a wall at y = 2.
  Sensor s;
  s.name = "c";
  s.world_from_camera = testing::LookAt({0, 0, 1}, {0, 1, 1});
  AnalyticScene scene{{Solid::Plane({0, 2, 0}, {0, -1, 0}, 3)}};
  std::vector<uint16_t> d;
  std::vector<uint8_t> ids;
  scene.Render(s, 8.0, &d, &ids);
  for (size_t i = 0; i < d.size(); i += 997) {
    EXPECT_EQ(d[i], 2000);
    EXPECT_EQ(ids[i], 3);
  }
}

TEST(AnalyticScene, TiltedFloorDepthMatchesClosedForm) {
  Sensor s;
  s.name = "c";
  s.world_from_camera = testing::LookAt({0, -2.5, 1.3}, {0, 0, 0.5});
  AnalyticScene scene{{Solid::Plane({0, 0, 0}, {0, 0, 1}, 1)}};
  std::vector<uint16_t> d;
  std::vector<uint8_t> ids;
  scene.Render(s, 20.0, &d, &ids);
  const Eigen::Matrix3d r = s.world_from_camera.block<3, 3>(0, 0);
  for (int row = 250; row < 480; row += 37) {
    for (int col = 0; col < 640; col += 53) {
      const Eigen::Vector3d ray = r * Eigen::Vector3d((col - 319.5) / 570.3, (row - 239.5) / 570.3, 1);
      const double z = -1.3 / ray.z();  // camera height over the floor along the ray
      EXPECT_NEAR(d[row * 640 + col], z * 1000.0, 0.5) << row << "," << col;
    }
  }
}

TEST(AnalyticScene, SphereNearestPointIsRadiusInFront) {
  Sensor s;
  s.name = "c";
  s.world_from_camera = testing::LookAt({0, -3, 1}, {0, 0, 1});
  AnalyticScene scene{{Solid::Sphere({0, 0, 1}, 0.25, 9)}};
  std::vector<uint16_t> d;
  std::vector<uint8_t> ids;
  scene.Render(s, 8.0, &d, &ids);
  // Pixel (320, 240) is 0.5 px off the axis; the depth there is 2.75 m within 1 mm.
  EXPECT_NEAR(d[240 * 640 + 320], 2750, 1);
  EXPECT_EQ(ids[240 * 640 + 320], 9);
  EXPECT_EQ(d[0], 0);
  EXPECT_EQ(ids[0], 0);
}

TEST(AnalyticScene, SolidsContainTheirInsideAndHaveTheirVolume) {
  const Solid box = Solid::Box({1, 2, 3}, {0.1, 0.2, 0.3}, Eigen::Matrix3d::Identity(), 1);
  EXPECT_TRUE(box.Contains({1.09, 2.19, 3.29}));
  EXPECT_FALSE(box.Contains({1.11, 2, 3}));
  EXPECT_NEAR(box.Volume(), 0.048, 1e-12);
  const Solid cyl = Solid::Cylinder({0, 0, 0}, {0, 0, 2}, 0.5, 1);
  EXPECT_TRUE(cyl.Contains({0.49, 0, 1.99}));
  EXPECT_FALSE(cyl.Contains({0, 0, 2.01}));
  EXPECT_NEAR(cyl.Volume(), M_PI * 0.25 * 2, 1e-12);
  // A ray down the cylinder's axis enters through the cap.
  EXPECT_NEAR(cyl.Intersect({0, 0, 5}, {0, 0, -1}, 0), 3.0, 1e-12);
  // A ray from the side hits the mantle.
  EXPECT_NEAR(cyl.Intersect({3, 0, 1}, {-1, 0, 0}, 0), 2.5, 1e-12);
}

TEST(AnalyticScene, RejectsDegenerateSolids) {
  EXPECT_THROW(Solid::Sphere({0, 0, 0}, 0, 1), std::invalid_argument);
  EXPECT_THROW(Solid::Cylinder({0, 0, 0}, {0, 0, 0}, 1, 1), std::invalid_argument);
  EXPECT_THROW(Solid::Plane({0, 0, 0}, {0, 0, 0}, 1), std::invalid_argument);
  EXPECT_THROW(Solid::Box({0, 0, 0}, {1, 1, 1}, 2 * Eigen::Matrix3d::Identity(), 1), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
