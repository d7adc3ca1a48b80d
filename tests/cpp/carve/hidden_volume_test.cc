// The volume hidden behind every view: two sensors at 90 degrees carve a blob behind two balls
// that neither sees; RemoveHiddenVolume (and CarvePersons with max_behind_surface_m) takes
// it away and keeps the balls.
#include "voxmocap/carve/hidden_volume.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "test_scenes.h"

namespace voxmocap {
namespace {

using testing::RenderScene;
using testing::RingRig;
using testing::Room;

// Two sensors of a ring of four: 90 degrees apart.
Rig RightAngleRig() {
  Rig four = RingRig(4);
  Rig rig;
  rig.sensors = {four.sensors[0], four.sensors[1]};
  return rig;
}

int64_t CountWithin(const CarveResult& c, const Eigen::Vector3d& centre, double radius) {
  int64_t n = 0;
  for (int64_t i = 0; i < c.NumOccupied(); ++i) {
    n += (c.grid.Centre(c.indices[3 * i], c.indices[3 * i + 1], c.indices[3 * i + 2]) - centre).norm() < radius;
  }
  return n;
}

// Two balls of one person, each between a sensor and the rig's middle: behind both (the
// middle, seen through each ball's silhouette by its sensor) the carving keeps a blob that
// nothing is in, 0.29-0.45 m behind either surface; each ball lies within 0.16 m of its own.
TEST(HiddenVolume, TwoViewsLoseTheBlobHiddenBehindBothAndKeepWhatTheySee) {
  const Rig rig = RightAngleRig();
  const Eigen::Vector3d middle(0, 0, 0.9);  // RingRig's target
  const double radius = 0.08, off = 0.45;
  // On each sensor's line of sight to the middle (sensors 2.5 m out, 0.4 m above it).
  const double rise = 0.4 * off / 2.5;
  const Eigen::Vector3d a = middle + Eigen::Vector3d(off * std::cos(0.3), off * std::sin(0.3), rise);
  const Eigen::Vector3d b = middle + Eigen::Vector3d(off * std::cos(0.3 + M_PI / 2), off * std::sin(0.3 + M_PI / 2), rise);
  AnalyticScene scene{Room()};
  scene.solids.push_back(Solid::Sphere(a, radius, 1));
  scene.solids.push_back(Solid::Sphere(b, radius, 1));
  const auto frames = RenderScene(rig, scene);
  CarveConfig off_config;
  off_config.max_behind_surface_m = 0;
  // Padded: the middle lies just outside the box of the balls' points.
  const CarveResult all = CarvePersons(rig, frames.Images(rig), 1, 0.01, 0.1, off_config)[0];
  const CarveResult kept = CarvePersons(rig, frames.Images(rig), 1, 0.01, 0.1, CarveConfig{})[0];  // 0.2 m
  ASSERT_EQ(kept.grid.size_vox, all.grid.size_vox);
  const int64_t hidden = CountWithin(all, middle, 0.06);
  EXPECT_GT(hidden, 300) << "the scene has no hidden blob to remove";
  EXPECT_EQ(CountWithin(kept, middle, 0.06), 0);
  // Every voxel of both balls stays, and nothing is added.
  for (const Eigen::Vector3d& ball : {a, b}) {
    const int64_t inside = CountWithin(all, ball, radius - 0.01);
    EXPECT_GT(inside, 1000);
    EXPECT_EQ(CountWithin(kept, ball, radius - 0.01), inside);
  }
  for (int64_t i = 0; i < kept.NumOccupied(); ++i) {
    EXPECT_EQ(all.occupancy[all.grid.Linear(kept.indices[3 * i], kept.indices[3 * i + 1], kept.indices[3 * i + 2])], 1);
  }
  // The occupancy and the indices agree, in linear order.
  EXPECT_EQ(OccupiedIndices(kept.occupancy, kept.grid.size_vox), kept.indices);
}

TEST(HiddenVolume, AVoxelNoSensorHasAReadingForGoes) {
  const Rig rig = RightAngleRig();
  AnalyticScene scene{Room()};
  scene.solids.push_back(Solid::Sphere({0, 0, 1.0}, 0.12, 1));
  auto frames = RenderScene(rig, scene);
  CarveConfig off;
  off.max_behind_surface_m = 0;
  const CarveResult all = CarvePersons(rig, frames.Images(rig), 1, 0.01, 0.0, off)[0];
  ASSERT_GT(all.NumOccupied(), 0);
  // Every reading gone (holes keep voxels under the default no_reading policy): nothing is
  // measured in front of any voxel, so none is seen as body.
  CarveResult c = all;
  for (auto& d : frames.depth) std::fill(d.begin(), d.end(), 0);
  RemoveHiddenVolume(rig, frames.Images(rig), 0.2, 0, &c);
  EXPECT_EQ(c.NumOccupied(), 0);
  EXPECT_EQ(std::count(c.occupancy.begin(), c.occupancy.end(), 1), 0);
}

TEST(HiddenVolume, RefusesBadSettings) {
  const Rig rig = RightAngleRig();
  const auto frames = RenderScene(rig, AnalyticScene{Room()});
  CarveResult c;
  EXPECT_THROW(RemoveHiddenVolume(rig, frames.Images(rig), 0.0, 0, &c), std::invalid_argument);
  EXPECT_THROW(RemoveHiddenVolume(rig, frames.Images(rig), 0.2, 0, nullptr), std::invalid_argument);
  CarveConfig bad;
  bad.max_behind_surface_m = -0.1;
  try {
    bad.Validate();
    ADD_FAILURE() << "a negative depth was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "carve.max_behind_surface_m: must be >= 0 (0: off), got -0.1");
  }
}

}  // namespace
}  // namespace voxmocap
