// The one-call pipeline against the stages composed one by one, on a small rendered scene.
#include "voxmocap/pipeline/skeleton_pipeline.h"
#include "voxmocap/pipeline/voxel_blocks.h"
#include "voxmocap/pipeline/model_settings.h"

#include <gtest/gtest.h>

#include <array>
#include <cstring>
#include <numeric>
#include <string>

#include "test_forests.h"
#include "test_scenes.h"
#include "voxmocap/forest/random.h"

namespace voxmocap {
namespace {

using forest::Forest;
using forest::VoxelForestPredictor;
using testing::BoxPerson;
using testing::LeaningForest;
using testing::RenderScene;
using testing::RingRig;
using testing::Room;

struct Scene {
  Rig rig = RingRig(3);
  std::vector<std::vector<uint16_t>> backgrounds;
  std::vector<std::vector<uint16_t>> depths;

  explicit Scene(const std::vector<Solid>& people, Rig r = RingRig(3)) : rig(std::move(r)) {
    backgrounds = RenderScene(rig, {Room()}).depth;
    std::vector<Solid> all = Room();
    all.insert(all.end(), people.begin(), people.end());
    depths = RenderScene(rig, {all}).depth;
  }
  std::vector<DepthView> Views(const std::vector<std::vector<uint16_t>>& images) const {
    std::vector<DepthView> v;
    for (size_t s = 0; s < images.size(); ++s) {
      v.push_back({images[s].data(), rig.sensors[s].intrinsics.width, rig.sensors[s].intrinsics.height});
    }
    return v;
  }
};

Scene TwoPeople() {
  std::vector<Solid> people = BoxPerson(-0.55, 0.1, 1);
  const std::vector<Solid> second = BoxPerson(0.6, -0.2, 2);
  people.insert(people.end(), second.begin(), second.end());
  return Scene(people);
}

// What a caller composing the stages gets (SkeletonTracker.process_by_stages in Python).
PipelineResult Composed(const Scene& scene, const VoxelForestPredictor& forest, const PipelineConfig& c) {
  const auto depths = scene.Views(scene.depths);
  const Segmentation seg = SegmentFrameSet(scene.rig, depths, scene.Views(scene.backgrounds), c.segment);
  std::vector<SensorImages> images;
  for (size_t s = 0; s < depths.size(); ++s) {
    images.push_back({depths[s], {seg.labels[s].data(), seg.widths[s], seg.heights[s]}});
  }
  const std::vector<CarveResult> carved =
      CarvePersons(scene.rig, images, static_cast<int>(seg.persons.size()), c.voxel_size_m, c.padding_m, c.carve);
  PipelineResult out;
  for (size_t p = 0; p < carved.size(); ++p) {
    if (carved[p].NumOccupied() == 0) continue;
    PersonSkeleton s;
    s.person_id = seg.persons[p].id;
    s.num_voxels = carved[p].NumOccupied();
    CarveResult grid = carved[p];
    if (c.canonical_heading) {
      s.heading = EstimateHeading(grid);
      grid = TurnToHeading(grid, s.heading);
    }
    const int64_t n = grid.NumOccupied();
    const VoxelBlocks blocks = GroupIntoBlocks(grid, c.classify_block_vox);
    std::vector<float> rows(static_cast<size_t>(blocks.NumBlocks()) * kNumParts);
    forest.Predict({grid.occupancy.data(), grid.grid.size_vox}, blocks.representatives.data(), blocks.NumBlocks(),
                   rows.data(), nullptr);
    std::vector<float> post(static_cast<size_t>(n) * kNumParts);
    SpreadBlockRows(blocks, rows.data(), kNumParts, post.data());
    const bool every_voxel = c.classify_block_vox == std::array<int, 3>{1, 1, 1};
    if (c.joints_from_blocks && !every_voxel) {
      // Mean shift on the blocks: one cell a block, weighing its voxels.
      std::vector<float> centres, voxels;
      BlockCells(grid, blocks, &centres, &voxels);
      std::vector<int> parts(kNumParts);
      std::iota(parts.begin(), parts.end(), 0);
      s.joints = EstimateJointsFromParts(centres.data(), rows.data(), blocks.NumBlocks(), parts, c.mean_shift, nullptr,
                                         voxels.data());
      RepairLimbJoints(centres.data(), rows.data(), blocks.NumBlocks(), parts, c.mean_shift, c.limb_repair, &s.joints,
                       nullptr, voxels.data());
    } else {
      const std::vector<float> centres = OccupiedCentres(grid);
      s.joints = EstimateJoints(centres.data(), post.data(), n, kNumParts, c.mean_shift);
      RepairLimbJoints(centres.data(), post.data(), n, c.mean_shift, c.limb_repair, &s.joints);
    }
    for (JointEstimate& j : s.joints) {
      if (c.canonical_heading && j.found) j.position_m = FromTurned(j.position_m, s.heading);
    }
    s.turned_carving = std::move(grid);
    s.posteriors = std::move(post);
    out.skeletons.push_back(std::move(s));
  }
  return out;
}

void ExpectSameSkeletons(const PipelineResult& a, const PipelineResult& b, bool compare_voxels) {
  ASSERT_EQ(a.skeletons.size(), b.skeletons.size());
  for (size_t p = 0; p < a.skeletons.size(); ++p) {
    const PersonSkeleton &x = a.skeletons[p], &y = b.skeletons[p];
    EXPECT_EQ(x.person_id, y.person_id);
    EXPECT_EQ(x.num_voxels, y.num_voxels);
    EXPECT_EQ(x.heading.yaw_rad, y.heading.yaw_rad);
    EXPECT_EQ(x.heading.pivot_m, y.heading.pivot_m);
    int found = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      EXPECT_EQ(x.joints[j].found, y.joints[j].found) << kJointNames[j];
      found += x.joints[j].found;
      if (x.joints[j].found) EXPECT_EQ(x.joints[j].position_m, y.joints[j].position_m) << kJointNames[j];
      EXPECT_EQ(x.joints[j].support, y.joints[j].support) << kJointNames[j];
      EXPECT_EQ(x.joints[j].confidence, y.joints[j].confidence) << kJointNames[j];
      EXPECT_EQ(x.joints[j].radius_m, y.joints[j].radius_m) << kJointNames[j];
    }
    EXPECT_GT(found, 6) << "a comparison of missing joints proves little";
    if (!compare_voxels) continue;
    ASSERT_TRUE(x.turned_carving && y.turned_carving);
    EXPECT_EQ(x.turned_carving->indices, y.turned_carving->indices);
    EXPECT_EQ(x.turned_carving->occupancy, y.turned_carving->occupancy);
    ASSERT_EQ(x.posteriors.size(), y.posteriors.size());
    EXPECT_EQ(0, std::memcmp(x.posteriors.data(), y.posteriors.data(), x.posteriors.size() * sizeof(float)));
  }
}

TEST(SkeletonPipeline, OneCallEqualsComposingTheStages) {
  const Scene scene = TwoPeople();
  auto forest = std::make_shared<const VoxelForestPredictor>(LeaningForest());
  for (const bool canonical : {false, true}) {
    for (const bool keep : {false, true}) {
      for (const bool joints_from_blocks : {true, false}) {
        PipelineConfig c;
        c.canonical_heading = canonical;
        c.keep_voxels = keep;
        c.joints_from_blocks = joints_from_blocks;
        // Every voxel classified as well as the default blocks.
        if (!canonical && keep) c.classify_block_vox = {1, 1, 1};
        const SkeletonPipeline pipeline(scene.rig, scene.backgrounds, forest, c);
        const PipelineResult got = pipeline.Process(scene.Views(scene.depths));
        SCOPED_TRACE(::testing::Message() << "canonical " << canonical << ", keep_voxels " << keep
                                          << ", joints_from_blocks " << joints_from_blocks);
        EXPECT_EQ(got.skeletons.size(), 2u);
        ExpectSameSkeletons(got, Composed(scene, *forest, c), keep);
        if (!keep) EXPECT_FALSE(got.skeletons[0].turned_carving.has_value());
        const StageTimings& t = got.timings;
        EXPECT_GE(t.total_ms, t.segment_ms + t.carve_ms + t.turn_ms + t.classify_ms + t.joints_ms);
        EXPECT_GT(t.classify_ms, 0.0);
        EXPECT_EQ(t.turn_ms > 0, canonical);
      }
    }
  }
}

// The hand-off asks for the earlier headings once, after carving, and settles this frame
// set's once, before the forest: the same skeletons as Process with those headings, and the
// headings settled are the result's.
TEST(SkeletonPipeline, TheHeadingHandOffGivesWhatTheEarlierHeadingsGive) {
  const Scene scene = TwoPeople();
  auto forest = std::make_shared<const VoxelForestPredictor>(LeaningForest());
  PipelineConfig c;
  c.canonical_heading = true;
  c.heading_sign = PipelineConfig::HeadingSign::kForest;
  const SkeletonPipeline pipeline(scene.rig, scene.backgrounds, forest, c);
  const auto all = scene.Views(scene.depths);
  const std::vector<bool> present(all.size(), true);
  const PipelineResult first = pipeline.Process(all, present);
  ASSERT_EQ(first.skeletons.size(), 2u);
  EarlierHeadings earlier = HeadingsOf(first);
  earlier[0].heading.yaw_rad = std::remainder(earlier[0].heading.yaw_rad + 0.2, 2 * M_PI);
  earlier[0].evidence = 5.0;  // enough to hold the first person's half turn
  const PipelineResult direct = pipeline.Process(all, present, earlier);
  // Followed, the first person turns from the earlier axis: not as afresh.
  ASSERT_EQ(direct.skeletons.size(), 2u);
  EXPECT_NE(direct.skeletons[0].heading.yaw_rad, first.skeletons[0].heading.yaw_rad);

  int asked = 0, settled = 0;
  EarlierHeadings handed;
  HeadingHandOff hand_off;
  hand_off.earlier = [&] {
    ++asked;
    EXPECT_EQ(settled, 0);
    return earlier;
  };
  hand_off.settled = [&](const EarlierHeadings& h) {
    ++settled;
    handed = h;
  };
  const PipelineResult got = pipeline.Process(all, present, hand_off);
  EXPECT_EQ(asked, 1);
  EXPECT_EQ(settled, 1);
  ExpectSameSkeletons(got, direct, false);
  const EarlierHeadings expected = HeadingsOf(direct);
  ASSERT_EQ(handed.size(), expected.size());
  for (size_t p = 0; p < handed.size(); ++p) {
    EXPECT_EQ(handed[p].heading.yaw_rad, expected[p].heading.yaw_rad);
    EXPECT_EQ(handed[p].heading.pivot_m, expected[p].heading.pivot_m);
    EXPECT_EQ(handed[p].evidence, expected[p].evidence);
  }
  // Nobody in view: the earlier headings are still asked for and none are settled.
  asked = settled = 0;
  handed = earlier;
  const PipelineResult empty = pipeline.Process(scene.Views(scene.backgrounds), present, hand_off);
  EXPECT_TRUE(empty.skeletons.empty());
  EXPECT_EQ(asked, 1);
  EXPECT_EQ(settled, 1);
  EXPECT_TRUE(handed.empty());
}

// HeadingHandOff::followed_axes stands for the config's heading_axes_followed in that frame
// set alone (live capture's lighter search): the bytes of a pipeline configured so.
TEST(SkeletonPipeline, TheHandOffsFollowedAxesStandForTheConfigsInOneFrameSet) {
  const Scene scene = TwoPeople();
  auto forest = std::make_shared<const VoxelForestPredictor>(LeaningForest());
  PipelineConfig c;
  c.canonical_heading = true;
  c.heading_sign = PipelineConfig::HeadingSign::kForest;
  c.heading_axes_followed = 4;
  // A box gives the forest little to tell axes apart by: no margin and no refinement (which
  // would bring any axis back to the box's own), so that another axis can win.
  c.refine_heading = false;
  c.heading_switch_margin = 0;
  PipelineConfig one = c;
  one.heading_axes_followed = 1;
  const SkeletonPipeline pipeline(scene.rig, scene.backgrounds, forest, c);
  const SkeletonPipeline one_axis(scene.rig, scene.backgrounds, forest, one);
  const auto all = scene.Views(scene.depths);
  const std::vector<bool> present(all.size(), true);
  const EarlierHeadings afresh = HeadingsOf(pipeline.Process(all, present));
  ASSERT_EQ(afresh.size(), 2u);
  // Earlier headings turned by several angles: for some, one axis and four must turn
  // somebody otherwise, or the override would go untested.
  bool differs = false;
  EarlierHeadings earlier;
  HeadingHandOff hand_off;
  hand_off.earlier = [&] { return earlier; };
  for (const double off : {M_PI / 2, M_PI / 3, M_PI / 4, 2 * M_PI / 3}) {
    SCOPED_TRACE(::testing::Message() << "earlier headings turned by " << off << " rad");
    earlier = afresh;
    for (EarlierHeading& e : earlier) e.heading.yaw_rad = std::remainder(e.heading.yaw_rad + off, 2 * M_PI);
    hand_off.followed_axes = 0;
    const PipelineResult searched = pipeline.Process(all, present, hand_off);
    ExpectSameSkeletons(searched, pipeline.Process(all, present, earlier), false);
    hand_off.followed_axes = 1;
    const PipelineResult lighter = pipeline.Process(all, present, hand_off);
    ExpectSameSkeletons(lighter, one_axis.Process(all, present, earlier), false);
    for (size_t p = 0; p < lighter.skeletons.size(); ++p) {
      differs = differs || lighter.skeletons[p].heading.yaw_rad != searched.skeletons[p].heading.yaw_rad;
    }
  }
  EXPECT_TRUE(differs) << "one axis and four turned everybody alike: the override was not tested";
  hand_off.followed_axes = 33;
  try {
    pipeline.Process(all, present, hand_off);
    ADD_FAILURE() << "33 followed axes were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("followed_axes must be in [0, 32] (0: the config's), got 33"), std::string::npos)
        << e.what();
  }
}

// Runs f, which must throw std::invalid_argument whose message holds `expected`.
template <class F>
void ExpectInvalidArgument(F&& f, const std::string& expected) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one saying '" << expected << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos)
        << "message '" << e.what() << "' does not say '" << expected << "'";
  }
}

// A person carved to fewer than min_person_voxels is not reported, nor is its heading
// handed on; the others are as without the rule.
// The skeletons of a scene's people under a config (canonical heading, the leaning forest),
// with the sensors `present` (empty: every one).
PipelineResult TurnedSkeletons(const Scene& scene, PipelineConfig c, const std::vector<bool>& present = {}) {
  c.canonical_heading = true;
  const SkeletonPipeline pipeline(scene.rig, scene.backgrounds,
                                  std::make_shared<const VoxelForestPredictor>(LeaningForest()), c);
  const auto all = scene.Views(scene.depths);
  return present.empty() ? pipeline.Process(all) : pipeline.Process(all, present);
}

TEST(SkeletonPipeline, APersonTooSmallToBeABodyIsNotReported) {
  const Scene scene = TwoPeople();
  PipelineConfig c;
  c.min_person_voxels = 0;
  const PipelineResult both = TurnedSkeletons(scene, c);
  ASSERT_EQ(both.skeletons.size(), 2u);
  const PersonSkeleton &a = both.skeletons[0], &b = both.skeletons[1];
  ASSERT_NE(a.num_voxels, b.num_voxels);
  const PersonSkeleton& larger = a.num_voxels > b.num_voxels ? a : b;
  c.min_person_voxels = std::min(a.num_voxels, b.num_voxels) + 1;
  const PipelineResult one = TurnedSkeletons(scene, c);
  ASSERT_EQ(one.skeletons.size(), 1u);
  EXPECT_EQ(one.skeletons[0].person_id, larger.person_id);
  EXPECT_EQ(one.skeletons[0].heading.yaw_rad, larger.heading.yaw_rad);
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(one.skeletons[0].joints[j].found, larger.joints[j].found);
    if (larger.joints[j].found) EXPECT_EQ(one.skeletons[0].joints[j].position_m, larger.joints[j].position_m);
  }
  EXPECT_EQ(HeadingsOf(one).size(), 1u);
  c.min_person_voxels = std::max(a.num_voxels, b.num_voxels) + 1;
  EXPECT_TRUE(TurnedSkeletons(scene, c).skeletons.empty());
  c.min_person_voxels = -1;
  ExpectInvalidArgument([&] { c.Validate(); }, "pipeline.min_person_voxels: must be >= 0, got -1");
}

// Sensors of a narrow field of view each see part of a person: a joint that fewer than
// min_joint_views of them (or than all but one) have in view is not found, the others are
// as without the rule; with one sensor absent the rule counts the two present.
TEST(SkeletonPipeline, AJointTooFewSensorsHaveInViewIsNotFound) {
  Rig narrow = RingRig(3);
  for (Sensor& s : narrow.sensors) s.intrinsics.fx = s.intrinsics.fy = 1400.0;  // ~25 degrees
  const Scene scene(BoxPerson(0.25, 0.1, 1), narrow);
  PipelineConfig c, ruled;
  c.min_joint_views = 0;
  ruled.min_joint_views = 2;
  const PipelineResult every = TurnedSkeletons(scene, c), kept = TurnedSkeletons(scene, ruled);
  ASSERT_EQ(every.skeletons.size(), 1u);
  ASSERT_EQ(kept.skeletons.size(), 1u);
  int dropped = 0, found = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    const JointEstimate &before = every.skeletons[0].joints[j], &after = kept.skeletons[0].joints[j];
    if (!before.found) {
      EXPECT_FALSE(after.found);
      continue;
    }
    const bool enough = scene.rig.SensorsWithInView(before.position_m) >= 2;
    EXPECT_EQ(after.found, enough) << kJointNames[j];
    if (enough) {
      ++found;
      EXPECT_EQ(after.position_m, before.position_m);
      EXPECT_EQ(after.confidence, before.confidence);
    } else {
      ++dropped;
      EXPECT_EQ(after.confidence, 0.0);
      EXPECT_TRUE(after.position_m.array().isNaN().all());
    }
  }
  EXPECT_GT(dropped, 0) << "every joint was in two views: the rule went untested";
  EXPECT_GT(found, 0);
  // Sensor 2 absent: two remain, and one view of them is enough.
  const std::vector<bool> two_present = {true, true, false};
  const PipelineResult two = TurnedSkeletons(scene, c, two_present);
  const PipelineResult two_ruled = TurnedSkeletons(scene, ruled, two_present);
  ASSERT_EQ(two.skeletons.size(), two_ruled.skeletons.size());
  for (size_t p = 0; p < two.skeletons.size(); ++p) {
    for (int j = 0; j < kNumJoints; ++j) {
      const JointEstimate& e = two.skeletons[p].joints[j];
      Rig present;
      present.sensors = {scene.rig.sensors[0], scene.rig.sensors[1]};
      EXPECT_EQ(two_ruled.skeletons[p].joints[j].found, e.found && present.SensorsWithInView(e.position_m) >= 1)
          << kJointNames[j];
    }
  }
  c.min_joint_views = 65;
  ExpectInvalidArgument([&] { c.Validate(); }, "pipeline.min_joint_views: must be in [0, 64], got 65");
}

TEST(SkeletonPipeline, NobodyInViewGivesNoSkeletonAndNoError) {
  const Scene scene({});
  const SkeletonPipeline pipeline(scene.rig, scene.backgrounds,
                                  std::make_shared<const VoxelForestPredictor>(LeaningForest()), {});
  const PipelineResult r = pipeline.Process(scene.Views(scene.backgrounds));
  EXPECT_TRUE(r.skeletons.empty());
  EXPECT_GE(r.timings.total_ms, r.timings.segment_ms);
  EXPECT_EQ(r.timings.classify_ms, 0.0);
}

TEST(SkeletonPipeline, RefusesBadInputWithClearErrors) {
  const Scene scene({});
  auto forest = std::make_shared<const VoxelForestPredictor>(LeaningForest());
  const SkeletonPipeline pipeline(scene.rig, scene.backgrounds, forest, {});
  const std::string second = scene.rig.sensors[1].name;
  auto views = scene.Views(scene.depths);
  views.pop_back();
  ExpectInvalidArgument([&] { pipeline.Process(views); }, "got 2 depth frames for 3 sensors");
  views = scene.Views(scene.depths);
  views[1].width = 320;
  ExpectInvalidArgument([&] { pipeline.Process(views); }, "320");
  views[1] = {nullptr, 640, 480};
  ExpectInvalidArgument([&] { pipeline.Process(views); }, "no depth frame for sensor '" + second + "'");

  auto short_backgrounds = scene.backgrounds;
  short_backgrounds[2].resize(100);
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, short_backgrounds, forest, {}); },
                        "background of sensor '" + scene.rig.sensors[2].name + "' has 100 pixels");
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, {scene.backgrounds[0]}, forest, {}); },
                        "got 1 backgrounds for 3 sensors");
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, nullptr, {}); }, "no forest");
  PipelineConfig bad;
  bad.padding_m = -1;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); }, "pipeline.padding_m");
  bad = {};
  bad.refine_heading_passes = 0;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.refine_heading_passes: must be in [1, 10], got 0");
  bad = {};
  bad.refine_heading_stop_deg = -1;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.refine_heading_stop_deg");
  bad = {};
  bad.heading_trees = -2;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_trees: must be >= 0 (0: every tree), got -2");
  bad = {};
  bad.heading_axes = 33;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_axes: must be in [1, 32], got 33");
  bad = {};
  bad.heading_axes_sample_every = 0;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_axes_sample_every: must be >= 1, got 0");
  bad = {};
  bad.heading_axes_followed = 0;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_axes_followed: must be in [1, 32], got 0");
  bad = {};
  bad.heading_switch_margin = std::nan("");
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_switch_margin: must be >= 0, got nan");
  bad = {};
  bad.heading_switch_margin_per_deg = -1;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_switch_margin_per_deg: must be >= 0, got -1");
  bad = {};
  bad.heading_evidence_keep = 1.0;
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, forest, bad); },
                        "pipeline.heading_evidence_keep: must be in [0, 1), got 1");
  {
    EarlierHeadings earlier(1);
    earlier[0].evidence = std::nan("");
    const auto all = scene.Views(scene.depths);
    ExpectInvalidArgument([&] { pipeline.Process(all, std::vector<bool>(all.size(), true), earlier); },
                          "an earlier heading is not finite");
  }
  // A model of another voxel size, or of another part table.
  auto coarse = std::make_shared<const VoxelForestPredictor>(LeaningForest(0.02));
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, coarse, {}); },
                        "trained on 0.02 m voxels");
  auto other_parts = std::make_shared<const VoxelForestPredictor>(LeaningForest(0.01, 9));
  ExpectInvalidArgument([&] { SkeletonPipeline(scene.rig, scene.backgrounds, other_parts, {}); },
                        "the model has 9 classes");
}

}  // namespace
}  // namespace voxmocap

namespace voxmocap {
namespace {

TEST(SkeletonPipeline, AnAbsentSensorIsAsIfTheRigNeverHadIt) {
  const Scene scene = TwoPeople();
  auto forest = std::make_shared<const VoxelForestPredictor>(LeaningForest());
  PipelineConfig c;
  c.keep_voxels = true;
  const SkeletonPipeline full(scene.rig, scene.backgrounds, forest, c);
  Rig two;
  two.sensors = {scene.rig.sensors[0], scene.rig.sensors[2]};
  const SkeletonPipeline without_middle(two, {scene.backgrounds[0], scene.backgrounds[2]}, forest, c);

  std::vector<DepthView> views = scene.Views(scene.depths);
  views[1] = {nullptr, 0, 0};  // never read
  const PipelineResult got = full.Process(views, {true, false, true});
  const std::vector<DepthView> all = scene.Views(scene.depths);
  const PipelineResult want = without_middle.Process({all[0], all[2]});
  ExpectSameSkeletons(got, want, true);
  // Two views carve less away than three: the absence changed the answer.
  const PipelineResult three = full.Process(all);
  auto voxels = [](const PipelineResult& r) {
    int64_t n = 0;
    for (const PersonSkeleton& s : r.skeletons) n += s.num_voxels;
    return n;
  };
  EXPECT_GT(voxels(got), voxels(three));

  ExpectInvalidArgument([&] { full.Process(views, {false, false, false}); }, "no sensor present");
  ExpectInvalidArgument([&] { full.Process(views, {true, true}); }, "presence flags");
}

TEST(ModelSettings, AModelCarriesItsPipelineSettings) {
  Forest f = LeaningForest(0.02);
  f.provenance_json = R"({"canonical_heading": true, "heading_sign": "forest",
    "mean_shift": {"target_radius_m": 0.15, "max_iterations": 12, "a_newer_field": 1},
    "limb_pairs": {"enabled": false, "wrist_reach_m": 0.3, "min_forearm_m": 0.0, "forearm_end_quantile": 0.7},
    "joint_offsets": {"r_wrist": {"constant_m": [0.01, -0.02, 0.03], "pull_m": 0.05},
                      "r_elbow": {"constant_m": [0, 0, 0], "pull_m": -0.01, "child_pull_m": -0.02},
                      "l_knee": {"constant_m": [0, 0, 0], "pull_m": [[1, 2, 3], [4, 5, 6], [7, 8, 9]]}}})";
  PipelineConfig base;
  base.num_threads = 1;
  base.padding_m = 0.07;
  const PipelineConfig c = PipelineConfigOfModel(f, base);
  EXPECT_EQ(c.voxel_size_m, 0.02);
  EXPECT_EQ(c.num_threads, 1);
  EXPECT_EQ(c.padding_m, 0.07);
  EXPECT_TRUE(c.canonical_heading);
  EXPECT_EQ(c.heading_sign, PipelineConfig::HeadingSign::kForest);
  EXPECT_EQ(c.mean_shift.target_radius_m, 0.15);
  EXPECT_EQ(c.mean_shift.max_iterations, 12);
  EXPECT_EQ(c.mean_shift.start_radius_m, MeanShiftConfig{}.start_radius_m);
  EXPECT_FALSE(c.limb_repair.enabled);
  EXPECT_EQ(c.limb_repair.wrist_reach_m, 0.3);
  EXPECT_EQ(c.limb_repair.elbow_reach_m, LimbRepairConfig{}.elbow_reach_m);
  EXPECT_EQ(c.limb_repair.min_forearm_m, 0.0);
  EXPECT_EQ(c.limb_repair.forearm_end_quantile, 0.7);
  EXPECT_EQ(c.limb_repair.forearm_end_min_weight, LimbRepairConfig{}.forearm_end_min_weight);
  int wrist = -1;
  for (int j = 0; j < kNumJoints; ++j) {
    if (std::string(kJointNames[j]) == "r_wrist") wrist = j;
  }
  ASSERT_GE(wrist, 0);
  EXPECT_EQ(c.turned_joint_constant_m[3 * wrist + 1], -0.02);
  // A number pulls by that much along the direction (the identity times it); a matrix row by row.
  const auto pull = [](const std::array<double, 9 * kNumJoints>& pulls, int joint) {
    return std::vector<double>(pulls.begin() + 9 * joint, pulls.begin() + 9 * joint + 9);
  };
  EXPECT_EQ(pull(c.joint_pull_m, wrist), (std::vector<double>{0.05, 0, 0, 0, 0.05, 0, 0, 0, 0.05}));
  EXPECT_EQ(pull(c.joint_pull_m, 0), std::vector<double>(9, 0.0));
  EXPECT_EQ(pull(c.joint_child_pull_m, kRElbow), (std::vector<double>{-0.02, 0, 0, 0, -0.02, 0, 0, 0, -0.02}));
  EXPECT_EQ(pull(c.joint_pull_m, kRElbow)[8], -0.01);
  EXPECT_EQ(pull(c.joint_child_pull_m, wrist), std::vector<double>(9, 0.0));  // absent: none
  EXPECT_EQ(pull(c.joint_pull_m, kLKnee), (std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}));

  // A model trained unturned has no turned-frame corrections to apply; none given, defaults.
  f.provenance_json = R"({"joint_offsets": {"r_wrist": {"constant_m": [1, 1, 1], "pull_m": 1}}})";
  const PipelineConfig plain = PipelineConfigOfModel(f);
  EXPECT_FALSE(plain.canonical_heading);
  EXPECT_EQ(plain.heading_sign, PipelineConfig::HeadingSign::kFeet);
  EXPECT_EQ(plain.joint_pull_m[9 * wrist], 0.0);
  EXPECT_EQ(plain.mean_shift.target_radius_m, MeanShiftConfig{}.target_radius_m);
  EXPECT_TRUE(plain.confidence_calibration.Empty());

  // The confidence's curve applies to turned and unturned models alike.
  f.provenance_json = R"({"confidence_calibration": {"r_wrist": {"confidence": [0.2, 0.6, 0.9],
    "probability": [0.1, 0.7, 0.95]}}})";
  const PipelineConfig calibrated = PipelineConfigOfModel(f);
  EXPECT_FALSE(calibrated.confidence_calibration.Empty());
  EXPECT_DOUBLE_EQ(calibrated.confidence_calibration.Apply(wrist, 0.3), 0.25);
  EXPECT_DOUBLE_EQ(calibrated.confidence_calibration.Apply(0, 0.4), 0.4);  // the head has no curve
}

TEST(ConfidenceCalibration, MapsThroughItsKnotsAndHoldsItsEnds) {
  ConfidenceCalibration c;
  EXPECT_TRUE(c.Empty());
  EXPECT_EQ(c.Apply(3, 0.37), 0.37);
  c.confidence[3] = {0.2, 0.6, 1.0};
  c.probability[3] = {0.1, 0.5, 0.9};
  c.Validate();
  EXPECT_FALSE(c.Empty());
  EXPECT_DOUBLE_EQ(c.Apply(3, 0.0), 0.1);
  EXPECT_DOUBLE_EQ(c.Apply(3, 0.2), 0.1);
  EXPECT_DOUBLE_EQ(c.Apply(3, 0.4), 0.3);
  EXPECT_DOUBLE_EQ(c.Apply(3, 0.8), 0.7);
  EXPECT_DOUBLE_EQ(c.Apply(3, 1.0), 0.9);
  EXPECT_EQ(c.Apply(4, 0.8), 0.8);
  ConfidenceCalibration bad = c;
  bad.probability[3] = {0.1, 0.5};
  ExpectInvalidArgument([&] { bad.Validate(); }, "3 confidences but 2 probabilities");
  bad = c;
  bad.confidence[3] = {0.2, 0.2, 1.0};
  ExpectInvalidArgument([&] { bad.Validate(); }, "the confidences must increase");
  bad = c;
  bad.probability[3] = {0.1, 0.5, 0.4};
  ExpectInvalidArgument([&] { bad.Validate(); }, "the probabilities must not decrease");
  bad = c;
  bad.probability[3] = {0.1, 0.5, 1.5};
  ExpectInvalidArgument([&] { bad.Validate(); }, "must lie in [0, 1]");
  bad = c;
  bad.confidence[3] = {0.5};
  bad.probability[3] = {0.5};
  ExpectInvalidArgument([&] { bad.Validate(); }, "at least 2 knots");
}

TEST(ModelSettings, MalformedSettingsAreRefusedByName) {
  Forest f = LeaningForest();
  auto refused = [&](const std::string& provenance, const std::string& expected) {
    f.provenance_json = provenance;
    ExpectInvalidArgument([&] { PipelineConfigOfModel(f); }, expected);
  };
  refused(R"({"heading_sign": "nose"})", "heading rule 'nose'");
  refused(R"({"mean_shift": {"target_radius_m": -1}})", "target_radius_m");
  refused(R"({"mean_shift": {"max_iterations": 2.5}})", "max_iterations");
  refused(R"({"limb_pairs": {"feet_follow_knees": 1}})", "feet_follow_knees");
  refused(R"({"canonical_heading": true, "joint_offsets": {"nose": {"constant_m": [0, 0, 0], "pull_m": 0}}})",
          "unknown joint 'nose'");
  refused(R"({"canonical_heading": true, "joint_offsets": {"head": {"constant_m": [0, 0], "pull_m": 0}}})",
          "constant_m");
  refused(R"({"canonical_heading": true, "joint_offsets": {"r_elbow": {"constant_m": [0, 0, 0], "pull_m": 0, "child_pull_m": "x"}}})",
          "child_pull_m");
  refused(R"({"canonical_heading": true, "joint_offsets": {"r_knee": {"constant_m": [0, 0, 0], "pull_m": [[1, 2, 3], [4, 5]]}}})",
          "r_knee.pull_m: expected a number or 3 rows of 3 numbers");
  refused(R"({"confidence_calibration": {"nose": {"confidence": [0, 1], "probability": [0, 1]}}})",
          "unknown joint 'nose'");
  refused(R"({"confidence_calibration": {"head": {"confidence": [0, 1]}}})", "probability");
  refused(R"({"confidence_calibration": {"head": {"confidence": [0, "a"], "probability": [0, 1]}}})",
          "confidence_calibration.head.confidence");
  refused(R"({"confidence_calibration": {"head": {"confidence": [0, 1], "probability": [1, 0]}}})",
          "model provenance.confidence_calibration: confidence calibration of 'head'");
  refused(R"([1, 2])", "model provenance");
  refused("{not json", "model provenance");
}

}  // namespace
}  // namespace voxmocap
