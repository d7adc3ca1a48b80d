// TrainConfig::class_balance: the subsample evens out the parts at the same size, the leaves
// weigh them back to their true shares, the draw is deterministic, a uniform draw keeps the
// old samples and bytes, and bad settings are refused.
#include <gtest/gtest.h>

#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"
#include "voxmocap/forest/voxel_feature.h"

namespace voxmocap::forest {
namespace {

// A box scene whose every 50th voxel is the rare part 2 (2%), the rest part 1.
SyntheticScene RareScene(uint64_t seed) {
  SyntheticScene s = MakeBoxScene(seed);
  for (int64_t i = 0; i < s.NumOccupied(); ++i) s.labels[i] = i % 50 == 0 ? 2 : 1;
  return s;
}

VoxelTrainingFrame FrameOf(const SyntheticScene& s) {
  return {OccupancyView{s.occupancy.data(), s.size_vox}, s.indices.data(), s.labels.data(), s.NumOccupied()};
}

double RareShare(const VoxelFeatureKind& kind) {
  int64_t rare = 0;
  for (size_t i = 0; i < kind.NumSamples(); ++i) rare += kind.Labels()[i] == 2;
  return static_cast<double>(rare) / static_cast<double>(kind.NumSamples());
}

TEST(ForestClassBalanceTest, DrawEvensOutThePartsAtTheSameSize) {
  const SyntheticScene a = RareScene(1), b = RareScene(2);
  const std::vector<VoxelTrainingFrame> frames{FrameOf(a), FrameOf(b)};
  VoxelFeatureKind uniform(frames, 20), half(frames, 20), full(frames, 20);
  uniform.SetClassBalance(0.0, 3);
  half.SetClassBalance(0.5, 3);
  full.SetClassBalance(1.0, 3);
  uniform.BuildSamples(0.04, 7);
  half.BuildSamples(0.04, 7);
  full.BuildSamples(0.04, 7);
  const double n = static_cast<double>(uniform.NumSamples());
  EXPECT_TRUE(uniform.LeafClassWeights().empty());
  EXPECT_NEAR(RareShare(uniform), 0.02, 0.01);
  // Part shares go as n_c^(1 - balance): 1:49 uniform, 1:7 at 0.5, 1:1 at 1.
  EXPECT_NEAR(RareShare(half), 1.0 / 8.0, 0.03);
  EXPECT_NEAR(RareShare(full), 0.5, 0.05);
  for (const VoxelFeatureKind* k : {&half, &full}) EXPECT_NEAR(static_cast<double>(k->NumSamples()) / n, 1.0, 0.05);
  // The leaves weigh each part by the inverse of its chance: the rare one 49 times less than
  // its draw made it at balance 1 (relative to the common part: their voxels' ratio).
  ASSERT_EQ(full.LeafClassWeights().size(), 3u);
  double common = 0, rare = 0;
  for (const SyntheticScene* s : {&a, &b}) {
    for (uint8_t l : s->labels) (l == 2 ? rare : common) += 1;
  }
  EXPECT_NEAR(full.LeafClassWeights()[1] / full.LeafClassWeights()[2], common / rare, 1e-6 * common / rare);
  EXPECT_NEAR(common / rare, 49.0, 0.5);
  EXPECT_EQ(full.LeafClassWeights()[0], 0.0);  // no voxels of part 0
  // A part cannot give more than its voxels: asked for 20%, the rare part is drawn whole
  // (2% of the voxels, a tenth of the draw) and the common one makes up the rest.
  VoxelFeatureKind capped(frames, 20);
  capped.SetClassBalance(1.0, 3);
  capped.BuildSamples(0.2, 7);
  EXPECT_NEAR(RareShare(capped), 0.1, 0.005);
  EXPECT_NEAR(capped.LeafClassWeights()[2], 1.0, 1e-9);
  // The same seed draws the same samples.
  VoxelFeatureKind again(frames, 20);
  again.SetClassBalance(1.0, 3);
  again.BuildSamples(0.04, 7);
  ASSERT_EQ(again.NumSamples(), full.NumSamples());
  for (size_t i = 0; i < full.NumSamples(); ++i) ASSERT_EQ(again.Labels()[i], full.Labels()[i]);
}

// One leaf for the whole set: its posterior is what the samples say of the parts' shares.
TrainConfig RootOnly(double balance) {
  TrainConfig c;
  c.num_trees = 1;
  c.num_classes = 3;
  c.window_vox = 20;
  c.subsample_fraction = 0.3;
  c.min_samples_leaf = 1000000;
  c.class_balance = balance;
  return c;
}

float RarePosterior(const Forest& forest, const SyntheticScene& s) {
  const VoxelForestPredictor predictor(forest);
  std::vector<float> posteriors(3);
  predictor.Predict(FrameOf(s).occupancy, s.indices.data(), 1, posteriors.data(), nullptr);
  return posteriors[2];
}

TEST(ForestClassBalanceTest, LeavesKeepThePartsTrueShares) {
  const SyntheticScene a = RareScene(3);
  for (double balance : {0.0, 0.5, 1.0}) {
    const Forest forest = TrainVoxelForest({FrameOf(a)}, RootOnly(balance));
    EXPECT_NEAR(RarePosterior(forest, a), 0.02, 0.004) << "balance " << balance;
  }
}

TEST(ForestClassBalanceTest, DeterministicAndAUniformDrawKeepsItsBytes) {
  const SyntheticScene a = RareScene(4), b = RareScene(5);
  const std::vector<VoxelTrainingFrame> frames{FrameOf(a), FrameOf(b)};
  TrainConfig c;
  c.num_trees = 2;
  c.max_depth = 8;
  c.num_candidates = 20;
  c.num_classes = 3;
  c.window_vox = 20;
  c.subsample_fraction = 0.1;
  c.class_balance = 0.7;
  c.num_threads = 1;
  const std::vector<uint8_t> one = SerializeForest(TrainVoxelForest(frames, c));
  c.num_threads = 2;
  EXPECT_EQ(SerializeForest(TrainVoxelForest(frames, c)), one);
  EXPECT_NE(c.ToJson().find("\"class_balance\":0.7"), std::string::npos);
  // 0 is the draw from before the setting existed: the config's JSON leaves it out.
  EXPECT_EQ(TrainConfig{}.ToJson().find("class_balance"), std::string::npos);
}

TEST(ForestClassBalanceTest, BadSettingsAreRefused) {
  TrainConfig c;
  for (double bad : {-0.1, 1.5, std::nan("")}) {
    c.class_balance = bad;
    try {
      c.Validate();
      ADD_FAILURE() << "class_balance " << bad << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("class_balance"), std::string::npos);
    }
  }
  TrainConfig pixel;
  pixel.class_balance = 0.5;
  EXPECT_THROW(TrainPixelForest({}, pixel, PixelFeatureConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::forest
