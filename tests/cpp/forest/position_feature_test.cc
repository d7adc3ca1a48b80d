// The position test (forest.h, kPositionTest): it learns what the occupancy code cannot,
// training stays deterministic, the fast predictor agrees with the reference exactly, the
// file round-trips, and a grid without a reference or a bad position node is refused.
#include <gtest/gtest.h>

#include <climits>
#include <cstring>

#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/predict.h"
#include "predict_options.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::forest {
namespace {

// A box scene relabelled by which side of a plane x = reference.x a voxel lies on (1 below,
// 2 at or above), with the reference at a random x inside the boxes: deep inside a box both
// sides look the same to any occupancy probe, and the reference moves from frame to frame,
// so only a test of the position from the reference separates them.
struct SidedScene {
  SyntheticScene scene;
  Eigen::Vector3i reference;
  OccupancyView View() const {
    OccupancyView v{scene.occupancy.data(), scene.size_vox};
    v.has_reference = true;
    v.reference_vox = reference;
    return v;
  }
  VoxelTrainingFrame Frame() const { return {View(), scene.indices.data(), scene.labels.data(), scene.NumOccupied()}; }
};

SidedScene MakeSidedScene(uint64_t seed) {
  SidedScene s{MakeBoxScene(seed), Eigen::Vector3i::Zero()};
  int lo = s.scene.size_vox.x(), hi = 0;
  for (int64_t i = 0; i < s.scene.NumOccupied(); ++i) {
    lo = std::min(lo, s.scene.indices[3 * i]);
    hi = std::max(hi, s.scene.indices[3 * i]);
  }
  SplitMix64 rng(seed * 7 + 1);
  s.reference = Eigen::Vector3i(static_cast<int>(rng.Between(lo + (hi - lo) / 4, hi - (hi - lo) / 4)),
                                static_cast<int>(rng.Between(-5, 5)), static_cast<int>(rng.Between(-5, 5)));
  for (int64_t i = 0; i < s.scene.NumOccupied(); ++i) {
    s.scene.labels[i] = s.scene.indices[3 * i] < s.reference.x() ? 1 : 2;
  }
  return s;
}

TrainConfig SidedConfig(double position_share) {
  TrainConfig c;
  c.num_trees = 2;
  c.max_depth = 10;
  c.num_candidates = 30;
  c.num_classes = 3;
  c.window_vox = 20;
  c.subsample_fraction = 0.1;
  c.position_share = position_share;
  return c;
}

double Accuracy(const Forest& f, const std::vector<SidedScene>& test) {
  const VoxelForestPredictor predictor(f);
  int64_t right = 0, total = 0;
  for (const SidedScene& s : test) {
    const int64_t n = s.scene.NumOccupied();
    std::vector<uint8_t> labels(n);
    predictor.Predict(s.View(), s.scene.indices.data(), n, nullptr, labels.data());
    for (int64_t i = 0; i < n; ++i) right += labels[i] == s.scene.labels[i];
    total += n;
  }
  return static_cast<double>(right) / static_cast<double>(total);
}

TEST(ForestPositionTest, LearnsTheSideThatOccupancyCannotSee) {
  std::vector<SidedScene> train, test;
  for (uint64_t seed = 1; seed <= 6; ++seed) train.push_back(MakeSidedScene(seed));
  for (uint64_t seed = 20; seed <= 22; ++seed) test.push_back(MakeSidedScene(seed));
  std::vector<VoxelTrainingFrame> frames;
  for (const SidedScene& s : train) frames.push_back(s.Frame());
  const Forest occupancy_only = TrainVoxelForest(frames, SidedConfig(0.0));
  const Forest with_position = TrainVoxelForest(frames, SidedConfig(0.3));
  EXPECT_FALSE(occupancy_only.UsesPosition());
  EXPECT_TRUE(with_position.UsesPosition());
  const double a0 = Accuracy(occupancy_only, test), a1 = Accuracy(with_position, test);
  std::printf("held-out accuracy: occupancy code only %.4f, with position tests %.4f\n", a0, a1);
  EXPECT_LT(a0, 0.9);
  EXPECT_GT(a1, 0.99);
}

TEST(ForestPositionTest, TrainingIsDeterministicAndIndependentOfThreads) {
  std::vector<SidedScene> train{MakeSidedScene(1), MakeSidedScene(2)};
  std::vector<VoxelTrainingFrame> frames{train[0].Frame(), train[1].Frame()};
  TrainConfig c = SidedConfig(0.3);
  c.num_threads = 1;
  const std::vector<uint8_t> one = SerializeForest(TrainVoxelForest(frames, c));
  c.num_threads = 2;
  EXPECT_EQ(SerializeForest(TrainVoxelForest(frames, c)), one);
  // Without position tests no extra random draw is made, so such models keep the bytes they
  // had before position tests existed; the config's JSON leaves the share out as well.
  EXPECT_EQ(TrainConfig{}.ToJson().find("position_share"), std::string::npos);
}

TEST(ForestPositionTest, TrainingRefusesFramesWithoutAReference) {
  const SidedScene s = MakeSidedScene(3);
  VoxelTrainingFrame f = s.Frame();
  f.occupancy.has_reference = false;
  EXPECT_THROW(TrainVoxelForest({f}, SidedConfig(0.3)), std::invalid_argument);
  EXPECT_NO_THROW(TrainVoxelForest({f}, SidedConfig(0.0)));
}

TEST(ForestPositionTest, FastEqualsReferenceAndTheFileRoundTrips) {
  std::vector<SidedScene> train{MakeSidedScene(4), MakeSidedScene(5)};
  std::vector<VoxelTrainingFrame> frames{train[0].Frame(), train[1].Frame()};
  TrainConfig c = SidedConfig(0.5);
  c.num_trees = 3;
  c.max_depth = 14;
  const Forest f = TrainVoxelForest(frames, c);
  const std::vector<uint8_t> bytes = SerializeForest(f);
  const Forest g = DeserializeForest(bytes.data(), bytes.size());
  EXPECT_EQ(SerializeForest(g), bytes);
  EXPECT_TRUE(g.UsesPosition());

  const SidedScene s = MakeSidedScene(30);
  // Every occupied voxel and every 3rd voxel of the grid, so that positions below, inside
  // and above each node's 32 bins all occur.
  std::vector<int32_t> idx = s.scene.indices;
  for (int x = 0; x < s.scene.size_vox.x(); x += 3) {
    for (int y = 0; y < s.scene.size_vox.y(); y += 3) {
      for (int z = 0; z < s.scene.size_vox.z(); z += 3) idx.insert(idx.end(), {x, y, z});
    }
  }
  const int64_t n = static_cast<int64_t>(idx.size() / 3);
  for (const Eigen::Vector3i shift : {Eigen::Vector3i(0, 0, 0), Eigen::Vector3i(-200, 90, 300)}) {
    OccupancyView v = s.View();
    v.reference_vox += shift;  // a reference far from the grid clamps to the end bins
    std::vector<float> ref_post(n * c.num_classes);
    std::vector<uint8_t> ref_labels(n);
    PredictVoxelsReference(g, v, idx.data(), n, ref_post.data(), ref_labels.data());
    const VoxelForestPredictor predictor(g);
    for (const PredictOptions& options : EveryPredictOption()) {
      std::vector<float> post(n * c.num_classes, -1.0f);
      std::vector<uint8_t> labels(n, 255);
      predictor.Predict(v, idx.data(), n, post.data(), labels.data(), options);
      EXPECT_EQ(0, std::memcmp(post.data(), ref_post.data(), post.size() * sizeof(float))) << Describe(options);
      EXPECT_EQ(labels, ref_labels) << Describe(options);
    }
  }
}

TEST(ForestPositionTest, AGridWithoutAReferenceIsRefused) {
  const SidedScene s = MakeSidedScene(6);
  const VoxelTrainingFrame frame = s.Frame();
  const Forest f = TrainVoxelForest({frame}, SidedConfig(0.5));
  ASSERT_TRUE(f.UsesPosition());
  const OccupancyView bare{s.scene.occupancy.data(), s.scene.size_vox};
  std::vector<float> post(s.scene.NumOccupied() * 3);
  std::vector<uint8_t> labels(s.scene.NumOccupied());
  EXPECT_THROW(VoxelForestPredictor(f).Predict(bare, s.scene.indices.data(), s.scene.NumOccupied(), post.data(),
                                               labels.data()),
               std::invalid_argument);
  EXPECT_THROW(PredictVoxelsReference(f, bare, s.scene.indices.data(), s.scene.NumOccupied(), post.data(),
                                      labels.data()),
               std::invalid_argument);
}

TEST(ForestPositionTest, BadPositionNodesAreRefused) {
  const SidedScene s = MakeSidedScene(7);
  const Forest good = TrainVoxelForest({s.Frame()}, SidedConfig(1.0));
  int32_t split = -1;
  for (size_t i = 0; i < good.trees[0].nodes.size() && split < 0; ++i) {
    if (good.trees[0].nodes[i].test == kPositionTest) split = static_cast<int32_t>(i);
  }
  ASSERT_GE(split, 0);
  const auto with = [&](int k, float v) {
    Forest f = good;
    f.trees[0].params[static_cast<size_t>(split) * kVoxelParamsPerNode + k] = v;
    return f;
  };
  EXPECT_NO_THROW(good.Validate());
  EXPECT_THROW(with(0, 3).Validate(), std::invalid_argument);                       // axis
  EXPECT_THROW(with(1, 0.5f).Validate(), std::invalid_argument);                    // origin not an integer
  EXPECT_THROW(with(1, kMaxPositionOrigin + 1).Validate(), std::invalid_argument);  // origin too far
  EXPECT_THROW(with(2, kMaxPositionShift + 1).Validate(), std::invalid_argument);   // shift
  EXPECT_THROW(with(4, 1).Validate(), std::invalid_argument);                       // stray parameter
  Forest pixel = good;
  pixel.feature_kind = FeatureKind::kDepthPixel;
  EXPECT_THROW(pixel.Validate(), std::invalid_argument);
}

TEST(ForestPositionTest, PositionBinsClampAndFloor) {
  EXPECT_EQ(PositionBin(0, 0, 0), 0);
  EXPECT_EQ(PositionBin(31, 0, 0), 31);
  EXPECT_EQ(PositionBin(32, 0, 0), 31);
  EXPECT_EQ(PositionBin(-1, 0, 0), 0);
  EXPECT_EQ(PositionBin(-17, -32, 2), 3);  // (-17 + 32) / 4 = 3.75
  EXPECT_EQ(PositionBin(-33, -32, 0), 0);
  EXPECT_EQ(PositionBin(1000, -32, 3), 31);
}

// Inference adds the reference to a bin origin and subtracts it from voxel indices: a
// reference near INT_MAX or INT_MIN overflowed int (undefined behaviour, wrong bins) before
// it was refused; training had the same hole at INT_MIN (|INT_MIN| is negative).
TEST(ForestPositionTest, ReferencesBeyondTheBoundAreRefused) {
  const SidedScene s = MakeSidedScene(6);
  TrainConfig c = SidedConfig(0.5);
  c.num_trees = 1;
  c.max_depth = 6;
  const Forest f = TrainVoxelForest({s.Frame()}, c);
  ASSERT_TRUE(f.UsesPosition());
  const VoxelForestPredictor predictor(f);
  const int64_t n = s.scene.NumOccupied();
  std::vector<uint8_t> labels(n);
  for (const Eigen::Vector3i r : {Eigen::Vector3i(INT_MAX - 5, 0, 0), Eigen::Vector3i(0, INT_MIN, 0),
                                  Eigen::Vector3i(0, 0, kMaxPositionReference + 1)}) {
    OccupancyView v = s.View();
    v.reference_vox = r;
    EXPECT_THROW(predictor.Predict(v, s.scene.indices.data(), n, nullptr, labels.data()), std::invalid_argument)
        << r.transpose();
    std::vector<float> post(n * c.num_classes);
    EXPECT_THROW(PredictVoxelsReference(f, v, s.scene.indices.data(), n, post.data(), labels.data()),
                 std::invalid_argument);
    VoxelTrainingFrame frame = s.Frame();
    frame.occupancy.reference_vox = r;
    EXPECT_THROW(TrainVoxelForest({frame}, c), std::invalid_argument) << r.transpose();
  }
  OccupancyView v = s.View();
  v.reference_vox = Eigen::Vector3i(kMaxPositionReference, -kMaxPositionReference, 0);
  EXPECT_NO_THROW(predictor.Predict(v, s.scene.indices.data(), n, nullptr, labels.data()));
}

}  // namespace
}  // namespace voxmocap::forest
