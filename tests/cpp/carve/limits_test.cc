// Sizes and thread counts from users are bounded before they are multiplied or handed to
// OpenMP: each case here crashed the process (SIGSEGV) before it was refused.
#include <gtest/gtest.h>

#include "test_scenes.h"
#include "voxmocap/carve/carver.h"
#include "voxmocap/core/threads.h"

namespace voxmocap {
namespace {

TEST(CarveLimits, GridWhoseVoxelCountOverflowsIsRefused) {
  GridSpec grid;
  grid.size_vox = Eigen::Vector3i(1 << 21, 1 << 21, 1 << 22);  // product 2^64 wraps to 0
  EXPECT_THROW(grid.Validate(), std::invalid_argument);
  grid.size_vox = Eigen::Vector3i(1 << 30, 1 << 30, 1 << 30);
  EXPECT_THROW(grid.Validate(), std::invalid_argument);
  grid.size_vox = Eigen::Vector3i(1 << 27, 1, 1);  // exactly the limit
  EXPECT_NO_THROW(grid.Validate());
  grid.size_vox = Eigen::Vector3i(1, 1 << 14, (1 << 13) + 1);
  EXPECT_THROW(grid.Validate(), std::invalid_argument);
}

TEST(CarveLimits, CarveRefusesTheOverflowingGridAndThreadCounts) {
  const Rig rig = testing::RingRig(3);
  AnalyticScene scene{testing::Room()};
  scene.solids.push_back(Solid::Sphere({0, 0, 1.0}, 0.2, 1));
  const auto frames = testing::RenderScene(rig, scene);
  GridSpec grid;
  grid.origin_m = Eigen::Vector3d(-0.3, -0.3, 0.7);
  grid.size_vox = Eigen::Vector3i(1 << 21, 1 << 21, 1 << 22);
  EXPECT_THROW(Carve(rig, frames.Images(rig), 1, grid), std::invalid_argument);
  grid.size_vox = Eigen::Vector3i(12, 12, 12);
  grid.voxel_size_m = 0.05;
  for (int threads : {100000, kMaxThreads + 1, -1}) {
    CarveConfig config;
    config.num_threads = threads;
    EXPECT_THROW(config.Validate(), std::invalid_argument) << threads;
    EXPECT_THROW(Carve(rig, frames.Images(rig), 1, grid, config), std::invalid_argument) << threads;
  }
  CarveConfig config;
  config.num_threads = kMaxThreads;
  EXPECT_NO_THROW(config.Validate());
  config.num_threads = 2;
  EXPECT_GT(Carve(rig, frames.Images(rig), 1, grid, config).NumOccupied(), 0);
}

}  // namespace
}  // namespace voxmocap
