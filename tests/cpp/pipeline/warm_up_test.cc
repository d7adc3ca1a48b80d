#include <gtest/gtest.h>

#include <memory>

#include "test_forests.h"
#include "test_scenes.h"
#include "voxmocap/pipeline/warm_up.h"
#include "voxmocap/segment/person_matching.h"

namespace voxmocap {
namespace {

using testing::LeaningForest;
using testing::RenderScene;
using testing::RingRig;
using testing::Room;

TEST(WarmUp, TheStandInStandsWhereTheRigLooks) {
  // A ring's axes meet over its centre; two sensors at 90 degrees meet over their target.
  EXPECT_LT(WhereTheRigLooks(RingRig(3)).norm(), 1e-9);
  Rig pair = RingRig(2, 2.6, 1.4, {0.5, -0.3, 1.0});
  pair.sensors[1].world_from_camera = testing::LookAt({0.5, 2.3, 1.2}, {0.5, -0.3, 1.0});
  EXPECT_LT((WhereTheRigLooks(pair) - Eigen::Vector2d(0.5, -0.3)).norm(), 1e-9);
  // One sensor: in front of it, on the floor.
  const Rig one = RingRig(1, 2.5, 1.2, {0, 0, 1.0});
  const Eigen::Vector2d ahead = WhereTheRigLooks(one) - one.sensors[0].CameraCentreWorld().head<2>();
  EXPECT_GT(ahead.norm(), 2.0);
  EXPECT_LT(ahead.norm(), 2.6);
}

TEST(WarmUp, EverySensorSeesOneStandInPersonInTheEmptyScene) {
  const Rig rig = RingRig(3);
  const std::vector<std::vector<uint16_t>> backgrounds = RenderScene(rig, {Room()}).depth;
  const std::vector<std::vector<uint16_t>> frames = StandInFrameSet(rig, backgrounds);
  std::vector<DepthView> d, b;
  for (size_t s = 0; s < frames.size(); ++s) {
    d.push_back({frames[s].data(), 640, 480});
    b.push_back({backgrounds[s].data(), 640, 480});
  }
  const Segmentation seg = SegmentFrameSet(rig, d, b);
  ASSERT_EQ(seg.persons.size(), 1u);
  EXPECT_LT(seg.persons[0].centroid_m.head<2>().norm(), 0.1);
  for (size_t s = 0; s < frames.size(); ++s) EXPECT_GT(seg.persons[0].pixels_per_sensor[s], 5000) << s;
  // Through a pipeline: one person, carved to a body's volume (~40-90 litres at 1 cm).
  const SkeletonPipeline pipeline(rig, backgrounds, std::make_shared<const forest::VoxelForestPredictor>(LeaningForest()),
                                  {});
  const PipelineResult r = pipeline.Process(d);
  ASSERT_EQ(r.skeletons.size(), 1u);
  EXPECT_GT(r.skeletons[0].num_voxels, 30000);
  EXPECT_LT(r.skeletons[0].num_voxels, 150000);
  EXPECT_NO_THROW(WarmUp(pipeline, frames));
  EXPECT_THROW(WarmUp(pipeline, {frames[0], frames[1]}), std::invalid_argument);
  EXPECT_THROW(WarmUp(pipeline, {frames[0], frames[1], std::vector<uint16_t>(10, 0)}), std::invalid_argument);
}

TEST(WarmUp, RefusesBackgroundsThatDoNotMatchTheRig) {
  const Rig rig = RingRig(2);
  EXPECT_THROW(StandInFrameSet(rig, {std::vector<uint16_t>(640 * 480, 3000)}), std::invalid_argument);
  EXPECT_THROW(StandInFrameSet(rig, {std::vector<uint16_t>(640 * 480, 3000), std::vector<uint16_t>(10, 0)}),
               std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
