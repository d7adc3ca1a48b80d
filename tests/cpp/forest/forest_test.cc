// The voxel feature, the split search and the trainer: known answers, determinism, checks.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/split_search.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::forest {
namespace {

using detail::BestSplit;
using detail::SplitChoice;
using detail::XLogX;

VoxelTrainingFrame FrameOf(const SyntheticScene& s) {
  return {{s.occupancy.data(), s.size_vox}, s.indices.data(), s.labels.data(), s.NumOccupied()};
}

double Accuracy(const Forest& forest, const std::vector<SyntheticScene>& scenes) {
  VoxelForestPredictor predictor(forest);
  int64_t right = 0, total = 0;
  for (const auto& s : scenes) {
    std::vector<float> post(s.NumOccupied() * forest.num_classes);
    std::vector<uint8_t> labels(s.NumOccupied());
    predictor.Predict({s.occupancy.data(), s.size_vox}, s.indices.data(), s.NumOccupied(), post.data(), labels.data());
    for (int64_t i = 0; i < s.NumOccupied(); ++i) right += labels[i] == s.labels[i];
    total += s.NumOccupied();
  }
  return static_cast<double>(right) / total;
}

TEST(ForestFeature, CodeBitsAndOutsideIsEmpty) {
  std::vector<uint8_t> occ(4 * 4 * 4, 0);
  const Eigen::Vector3i n(4, 4, 4);
  auto at = [&](int x, int y, int z) -> uint8_t& { return occ[(x * 4 + y) * 4 + z]; };
  at(1, 1, 1) = 1;
  at(2, 1, 1) = 7;  // any non-zero byte is occupied
  at(1, 1, 3) = 1;
  const OccupancyView g{occ.data(), n};
  // Delta_1 = +x, Delta_2 = 0, Delta_3 = +2z, Delta_4 = outside (-5 x), Delta_5 = +y (empty).
  const int16_t d[15] = {1, 0, 0, 0, 0, 0, 0, 0, 2, -5, 0, 0, 0, 1, 0};
  EXPECT_EQ(VoxelCode(g, 1, 1, 1, d), 0b00111);
  EXPECT_EQ(VoxelCode(g, 3, 3, 3, d), 0);  // (3,3,3) empty; probes beyond the grid read empty
  EXPECT_FALSE(g.Occupied(-1, 0, 0));
  EXPECT_FALSE(g.Occupied(0, 4, 0));
}

TEST(ForestFeature, PackedBitsReadAsTheByteGridInsideAndOutside) {
  // z sizes around the 64-bit word boundary, random occupancy, probes beyond every face.
  for (int nz : {1, 63, 64, 65, 130}) {
    const Eigen::Vector3i n(5, 3, nz);
    std::vector<uint8_t> occ(static_cast<size_t>(n.prod()));
    SplitMix64 rng(nz);
    for (auto& b : occ) b = rng.Between(0, 2) == 0 ? static_cast<uint8_t>(rng.Between(1, 255)) : 0;
    const OccupancyView g{occ.data(), n};
    const OccupancyBits bits(g);
    for (int x = -2; x < n.x() + 2; ++x)
      for (int y = -2; y < n.y() + 2; ++y)
        for (int z = -70; z < n.z() + 70; ++z) ASSERT_EQ(bits.Occupied(x, y, z), g.Occupied(x, y, z)) << x << " " << y << " " << z;
    // Packed reflected along x, it reads as the byte grid at the reflected x.
    const OccupancyBits mirrored(g, /*mirror_x=*/true);
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z) ASSERT_EQ(mirrored.Occupied(x, y, z), g.Occupied(n.x() - 1 - x, y, z));
  }
}

TEST(ForestFeature, DrawnOffsetsStayInTheWindowAndCoverIt) {
  SyntheticScene s = MakeBoxScene(1);
  std::vector<VoxelTrainingFrame> frames{FrameOf(s)};
  VoxelFeatureKind kind(frames, 70);
  SplitMix64 rng(3);
  int lo = 0, hi = 0;
  for (int i = 0; i < 2000; ++i) {
    for (int16_t v : kind.Draw(rng).d) {
      lo = std::min<int>(lo, v);
      hi = std::max<int>(hi, v);
    }
  }
  EXPECT_EQ(lo, -35);
  EXPECT_EQ(hi, 35);
}

TEST(ForestSplit, SubsetFindsWhatNoThresholdCan) {
  // Two classes; bins 0 and 3 hold class 0, bins 1 and 2 class 1: no single threshold
  // separates them, a subset does.
  const int B = 4, C = 2;
  const uint32_t hist[B * C] = {10, 0, 0, 10, 0, 10, 10, 0};
  const uint32_t parent[C] = {20, 20};
  XLogX xlogx(100);
  const SplitChoice t = BestSplit(hist, B, C, parent, 40, TestFamily::kThreshold, 1, xlogx);
  const SplitChoice s = BestSplit(hist, B, C, parent, 40, TestFamily::kSubset, 1, xlogx);
  ASSERT_TRUE(t.valid);
  ASSERT_TRUE(s.valid);
  EXPECT_NEAR(s.gain_nats, std::log(2.0), 1e-12);  // a perfect split gains the whole entropy
  EXPECT_LT(t.gain_nats, 0.5 * std::log(2.0));
  EXPECT_TRUE(s.left_bins == 0b1001u || s.left_bins == 0b0110u) << s.left_bins;
  EXPECT_EQ(t.left_bins, (1u << t.tau) - 1);
}

TEST(ForestSplit, MinCountAndDegenerateHistograms) {
  const uint32_t hist[2 * 2] = {1, 0, 0, 30};
  const uint32_t parent[2] = {1, 30};
  XLogX xlogx(100);
  EXPECT_TRUE(BestSplit(hist, 2, 2, parent, 31, TestFamily::kSubset, 1, xlogx).valid);
  EXPECT_FALSE(BestSplit(hist, 2, 2, parent, 31, TestFamily::kSubset, 2, xlogx).valid);
  const uint32_t one_bin[2 * 2] = {5, 5, 0, 0};
  const uint32_t p2[2] = {5, 5};
  EXPECT_FALSE(BestSplit(one_bin, 2, 2, p2, 10, TestFamily::kThreshold, 1, xlogx).valid);
}

TrainConfig SmallConfig() {
  TrainConfig c;
  c.num_trees = 3;
  c.max_depth = 14;
  c.num_candidates = 150;
  c.window_vox = 16;
  c.subsample_fraction = 0.3;
  c.min_samples_leaf = 3;
  c.num_classes = kBoxSceneClasses;
  c.seed = 7;
  return c;
}

TEST(ForestTrain, LearnsTheKnownAnswerOnHeldOutScenes) {
  std::vector<SyntheticScene> train, test;
  for (int i = 0; i < 10; ++i) train.push_back(MakeBoxScene(100 + i));
  for (int i = 0; i < 5; ++i) test.push_back(MakeBoxScene(900 + i));
  std::vector<VoxelTrainingFrame> frames;
  for (const auto& s : train) frames.push_back(FrameOf(s));
  for (TestFamily family : {TestFamily::kSubset, TestFamily::kThreshold}) {
    TrainConfig c = SmallConfig();
    c.test_family = family;
    const auto t0 = std::chrono::steady_clock::now();
    const Forest f = TrainVoxelForest(frames, c);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double acc = Accuracy(f, test);
    std::printf("known answer, %s tests: held-out accuracy %.4f (train %.4f), %lld nodes, depth %d, %.2f s\n",
                TestFamilyName(family), acc, Accuracy(f, train), static_cast<long long>(f.NumNodes()), f.MaxDepth(), s);
    if (family == TestFamily::kSubset) EXPECT_GE(acc, 0.95);
    EXPECT_GE(acc, 0.9);
  }
}

TEST(ForestTrain, SameSeedSameBytesWithOneOrTwoThreads) {
  std::vector<SyntheticScene> train;
  for (int i = 0; i < 4; ++i) train.push_back(MakeBoxScene(200 + i));
  std::vector<VoxelTrainingFrame> frames;
  for (const auto& s : train) frames.push_back(FrameOf(s));
  TrainConfig c = SmallConfig();
  c.max_depth = 8;
  c.num_candidates = 40;
  c.max_split_samples = 500;  // so that the subset draw is exercised
  c.num_threads = 1;
  const auto one = SerializeForest(TrainVoxelForest(frames, c));
  c.num_threads = 2;
  const auto two = SerializeForest(TrainVoxelForest(frames, c));
  EXPECT_EQ(one, two);
  c.seed += 1;
  EXPECT_NE(one, SerializeForest(TrainVoxelForest(frames, c)));
}

TEST(ForestTrain, ALevelBudgetStillLearnsAndStaysDeterministic) {
  // A budget far below the samples of a level: every node chooses its split on its share
  // (at least kMinSplitSubset), the forest still learns the rule, and the result does not
  // depend on the thread count.
  std::vector<SyntheticScene> train, test;
  for (int i = 0; i < 10; ++i) train.push_back(MakeBoxScene(100 + i));
  for (int i = 0; i < 5; ++i) test.push_back(MakeBoxScene(900 + i));
  std::vector<VoxelTrainingFrame> frames;
  for (const auto& s : train) frames.push_back(FrameOf(s));
  TrainConfig c = SmallConfig();
  c.level_split_samples = 2000;
  c.num_threads = 1;
  const Forest budgeted = TrainVoxelForest(frames, c);
  c.num_threads = 2;
  EXPECT_EQ(SerializeForest(budgeted), SerializeForest(TrainVoxelForest(frames, c)));
  c.level_split_samples = 0;
  EXPECT_NE(SerializeForest(budgeted), SerializeForest(TrainVoxelForest(frames, c)));
  EXPECT_GE(Accuracy(budgeted, test), 0.9);
}

TEST(ForestTrain, ProgressIsReportedPerLevel) {
  SyntheticScene s = MakeBoxScene(5);
  std::vector<VoxelTrainingFrame> frames{FrameOf(s)};
  TrainConfig c = SmallConfig();
  c.num_trees = 2;
  c.max_depth = 3;
  c.num_candidates = 10;
  std::vector<TrainProgress> seen;
  const Forest f = TrainVoxelForest(frames, c, [&](const TrainProgress& p) { seen.push_back(p); });
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.front().tree, 0);
  EXPECT_EQ(seen.front().depth, 0);
  EXPECT_EQ(seen.front().level_nodes, 1);
  EXPECT_EQ(seen.back().tree, 1);
  EXPECT_NE(seen.back().message.find("depth"), std::string::npos);
  EXPECT_LE(f.MaxDepth(), 3);
}

TEST(ForestTrain, LeavesRespectMinSamplesAndDepth) {
  SyntheticScene s = MakeBoxScene(6);
  std::vector<VoxelTrainingFrame> frames{FrameOf(s)};
  TrainConfig c = SmallConfig();
  c.num_trees = 1;
  c.max_depth = 5;
  c.subsample_fraction = 1.0;
  c.min_samples_leaf = 50;
  c.num_candidates = 30;
  const Forest f = TrainVoxelForest(frames, c);
  EXPECT_LE(f.MaxDepth(), 5);
  // Leaves only: at most n / min_samples_leaf of them.
  EXPECT_LE(f.NumLeaves(), s.NumOccupied() / 50);
}

TEST(ForestTrain, BadInputThrows) {
  SyntheticScene s = MakeBoxScene(8);
  TrainConfig c = SmallConfig();
  std::vector<VoxelTrainingFrame> frames{FrameOf(s)};
  EXPECT_THROW(TrainVoxelForest({}, c), std::invalid_argument);
  auto bad = c;
  bad.num_trees = 0;
  EXPECT_THROW(TrainVoxelForest(frames, bad), std::invalid_argument);
  bad = c;
  bad.window_vox = 300;
  EXPECT_THROW(TrainVoxelForest(frames, bad), std::invalid_argument);
  bad = c;
  bad.subsample_fraction = 0;
  EXPECT_THROW(TrainVoxelForest(frames, bad), std::invalid_argument);
  // A label beyond num_classes, an index outside the grid, an empty voxel.
  SyntheticScene t = s;
  t.labels[3] = kBoxSceneClasses;
  std::vector<VoxelTrainingFrame> f1{FrameOf(t)};
  EXPECT_THROW(TrainVoxelForest(f1, c), std::invalid_argument);
  t = s;
  t.indices[0] = 64;
  std::vector<VoxelTrainingFrame> f2{FrameOf(t)};
  EXPECT_THROW(TrainVoxelForest(f2, c), std::invalid_argument);
  t = s;
  t.occupancy[(static_cast<int64_t>(t.indices[0]) * 40 + t.indices[1]) * 48 + t.indices[2]] = 0;
  std::vector<VoxelTrainingFrame> f3{FrameOf(t)};
  EXPECT_THROW(TrainVoxelForest(f3, c), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::forest
