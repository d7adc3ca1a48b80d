// Fast inference against the reference, exactly, for every layout, kernel and thread count.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>

#include "voxmocap/forest/predict.h"
#include "predict_options.h"
#include "voxmocap/forest/synthetic.h"
#include "voxmocap/forest/trainer.h"

namespace voxmocap::forest {
namespace {

VoxelTrainingFrame FrameOf(const SyntheticScene& s) {
  return {{s.occupancy.data(), s.size_vox}, s.indices.data(), s.labels.data(), s.NumOccupied()};
}

// A full random tree of the given depth, offsets anywhere in the window, random tests and
// posteriors: what training would rarely produce, for the edges of the grid and window.
Tree RandomTree(int depth, int window, int num_classes, SplitMix64& rng) {
  Tree t;
  const int half = window / 2;
  const int num_nodes = (1 << (depth + 1)) - 1;
  t.nodes.resize(num_nodes);
  t.params.assign(static_cast<size_t>(num_nodes) * kVoxelParamsPerNode, 0.0f);
  int leaves = 0;
  for (int i = 0; i < num_nodes; ++i) {
    if (2 * i + 1 < num_nodes) {
      t.nodes[i].left = 2 * i + 1;
      t.nodes[i].left_bins = static_cast<uint32_t>(rng.Next());
      t.nodes[i].test = static_cast<uint8_t>(rng.Below(2));
      for (int k = 0; k < kVoxelParamsPerNode; ++k) {
        // Often the extremes, so that the padding is exercised.
        const int v = rng.Below(4) == 0 ? (rng.Below(2) ? half : -half) : static_cast<int>(rng.Between(-half, half));
        t.params[static_cast<size_t>(i) * kVoxelParamsPerNode + k] = static_cast<float>(v);
      }
    } else {
      t.nodes[i].leaf = leaves++;
      std::vector<float> row(num_classes);
      float sum = 0;
      for (float& v : row) sum += (v = static_cast<float>(rng.Below(5)));  // ties happen
      if (sum == 0) row[0] = sum = 1;
      for (float& v : row) t.leaf_posteriors.push_back(v / sum);
    }
  }
  return t;
}

// A forest of `trees` random trees of that depth (RandomTree), drawn in order from rng.
Forest RandomForest(int trees, int depth, int window, int num_classes, SplitMix64& rng) {
  Forest f;
  f.window_vox = window;
  f.num_classes = num_classes;
  for (int t = 0; t < trees; ++t) f.trees.push_back(RandomTree(depth, window, num_classes, rng));
  return f;
}

// The predictor's posteriors and labels of the voxels `idx` equal the reference's, to the
// bit, in every layout, kernel and thread count; with each_output_alone, also when only the
// labels or only the posteriors are asked for.
void ExpectPredictionsEqualReference(const Forest& f, const VoxelForestPredictor& predictor, const OccupancyView& g,
                                     const std::vector<int32_t>& idx, bool each_output_alone = false) {
  const int64_t m = static_cast<int64_t>(idx.size() / 3);
  std::vector<float> ref_post(m * f.num_classes);
  std::vector<uint8_t> ref_labels(m);
  PredictVoxelsReference(f, g, idx.data(), m, ref_post.data(), ref_labels.data());
  for (const PredictOptions& options : EveryPredictOption()) {
    std::vector<float> post(m * f.num_classes, -1.0f);
    std::vector<uint8_t> labels(m, 255);
    predictor.Predict(g, idx.data(), m, post.data(), labels.data(), options);
    EXPECT_EQ(0, std::memcmp(post.data(), ref_post.data(), post.size() * sizeof(float)))
        << m << " voxels, " << Describe(options);
    EXPECT_EQ(labels, ref_labels) << m << " voxels, " << Describe(options);
    if (!each_output_alone) continue;
    std::vector<uint8_t> only_labels(m, 255);
    predictor.Predict(g, idx.data(), m, nullptr, only_labels.data(), options);
    EXPECT_EQ(only_labels, ref_labels) << m << " voxels, " << Describe(options);
    std::vector<float> only_post(m * f.num_classes, -1.0f);
    predictor.Predict(g, idx.data(), m, only_post.data(), nullptr, options);
    EXPECT_EQ(0, std::memcmp(only_post.data(), ref_post.data(), only_post.size() * sizeof(float)))
        << m << " voxels, " << Describe(options);
  }
}

void ExpectFastEqualsReference(const Forest& f, const SyntheticScene& s) {
  const OccupancyView g{s.occupancy.data(), s.size_vox};
  // Every voxel of the grid, occupied or not, so that probes from the faces leave the grid.
  std::vector<int32_t> all;
  for (int x = 0; x < s.size_vox.x(); x += 5) {
    for (int y = 0; y < s.size_vox.y(); y += 4) {
      for (int z = 0; z < s.size_vox.z(); ++z) all.insert(all.end(), {x, y, z});
    }
  }
  const VoxelForestPredictor predictor(f);
  ExpectPredictionsEqualReference(f, predictor, g, s.indices);
  ExpectPredictionsEqualReference(f, predictor, g, all);
}

TEST(ForestPredict, FastEqualsReferenceOnATrainedForest) {
  std::vector<SyntheticScene> train{MakeBodyScene(1), MakeBodyScene(2)};
  std::vector<VoxelTrainingFrame> frames{FrameOf(train[0]), FrameOf(train[1])};
  TrainConfig c;
  c.num_trees = 3;
  c.max_depth = 12;
  c.num_candidates = 20;
  c.num_classes = kBodySceneClasses;
  c.subsample_fraction = 0.05;
  const Forest f = TrainVoxelForest(frames, c);
  ExpectFastEqualsReference(f, MakeBodyScene(3));
}

TEST(ForestPredict, FastEqualsReferenceOnRandomForestsAtTheWindowEdges) {
  SplitMix64 rng(11);
  for (int window : {2, 15, 70, kMaxWindowVox}) {
    Forest f = RandomForest(4, 7, window, 9, rng);
    f.trees.push_back(RandomTree(0, window, f.num_classes, rng));  // a tree that is one leaf
    f.Validate();
    ExpectFastEqualsReference(f, MakeBoxScene(static_cast<uint64_t>(window)));
  }
}

// A call shares its voxels between the cores from 1024 voxels a core (predict.cc's Share):
// counts on both sides of one and two cores' worth, where the heading's sampled predictions
// fall, against the reference in every layout, kernel and thread count.
TEST(ForestPredict, FastEqualsReferenceAroundWhereTheCoresShareTheVoxels) {
  SplitMix64 rng(31);
  const SyntheticScene s = MakeBodyScene(6);
  const OccupancyView g{s.occupancy.data(), s.size_vox};
  const int64_t n = s.NumOccupied();
  const Forest f = RandomForest(2, 10, 70, 9, rng);
  const VoxelForestPredictor predictor(f);
  for (int64_t m : {int64_t{1023}, int64_t{2047}, int64_t{2048}, int64_t{5000}, int64_t{8193}}) {
    ASSERT_GE(3 * n, m) << "the scene has too few voxels for this test";
    std::vector<int32_t> idx;
    for (int64_t i = 0; i < m; ++i) {
      const int64_t v = (i * 3) % n;  // every third voxel, round again when past the end
      idx.insert(idx.end(), &s.indices[3 * v], &s.indices[3 * v + 3]);
    }
    ExpectPredictionsEqualReference(f, predictor, g, idx);
  }
}

// A view of mapped columns (OccupancyView::columns, as a turned carving is read) predicts
// what the same grid copied out does, in every copied layout, kernel and thread count; the
// direct layout and the reference refuse it.
TEST(ForestPredict, MappedColumnsPredictAsTheCopiedGrid) {
  SplitMix64 rng(41);
  const SyntheticScene s = MakeBodyScene(7);
  const Eigen::Vector3i n = s.size_vox;
  // The grid mirrored in x and y, read from the scene's bytes; a band of columns left empty.
  std::vector<int64_t> columns(static_cast<size_t>(n.x()) * n.y());
  std::vector<uint8_t> copied(s.occupancy.size(), 0);
  for (int x = 0; x < n.x(); ++x) {
    for (int y = 0; y < n.y(); ++y) {
      const int64_t from = (static_cast<int64_t>(n.x() - 1 - x) * n.y() + (n.y() - 1 - y)) * n.z();
      const bool empty = x % 7 == 3;
      columns[static_cast<size_t>(x) * n.y() + y] = empty ? -1 : from;
      if (!empty) std::copy(&s.occupancy[from], &s.occupancy[from] + n.z(), &copied[(int64_t{x} * n.y() + y) * n.z()]);
    }
  }
  std::vector<int32_t> idx;
  for (int x = 0; x < n.x(); x += 3) {
    for (int y = 0; y < n.y(); y += 2) {
      for (int z = 0; z < n.z(); z += 2) idx.insert(idx.end(), {x, y, z});
    }
  }
  const int64_t m = static_cast<int64_t>(idx.size() / 3);
  const Forest f = RandomForest(3, 9, 70, 9, rng);
  const VoxelForestPredictor predictor(f);
  const OccupancyView dense{copied.data(), n};
  OccupancyView mapped{s.occupancy.data(), n};
  mapped.columns = columns.data();
  std::vector<float> want(m * f.num_classes);
  std::vector<uint8_t> labels(m);
  PredictVoxelsReference(f, dense, idx.data(), m, want.data(), labels.data());
  for (const PredictOptions& options : EveryPredictOption()) {
    std::vector<float> got(m * f.num_classes, -1.0f);
    if (options.layout == GridLayout::kDirect) {
      EXPECT_THROW(predictor.Predict(mapped, idx.data(), m, got.data(), nullptr, options), std::invalid_argument);
      continue;
    }
    predictor.Predict(mapped, idx.data(), m, got.data(), nullptr, options);
    EXPECT_EQ(0, std::memcmp(got.data(), want.data(), got.size() * sizeof(float))) << Describe(options);
  }
  EXPECT_THROW(PredictVoxelsReference(f, mapped, idx.data(), m, want.data(), labels.data()), std::invalid_argument);
}

// The first k trees of a forest (PredictOptions::num_trees) give the same bits as a forest of
// those k trees, in every layout and kernel; 0 and more than the forest has mean every tree.
TEST(ForestPredict, FirstTreesEqualAForestOfThoseTrees) {
  SplitMix64 rng(23);
  const Forest f = RandomForest(4, 8, 40, 11, rng);
  f.Validate();
  const SyntheticScene s = MakeBoxScene(7);
  const OccupancyView g{s.occupancy.data(), s.size_vox};
  const int64_t n = s.NumOccupied();
  const VoxelForestPredictor predictor(f);
  for (int k : {0, 1, 2, 4, 9}) {
    Forest first = f;
    if (k > 0 && k < 4) first.trees.resize(k);
    std::vector<float> expected(n * f.num_classes);
    std::vector<uint8_t> expected_labels(n);
    PredictVoxelsReference(first, g, s.indices.data(), n, expected.data(), expected_labels.data());
    for (PredictOptions options : EveryPredictOption()) {
      options.num_trees = k;
      std::vector<float> post(n * f.num_classes, -1.0f);
      std::vector<uint8_t> labels(n, 255);
      predictor.Predict(g, s.indices.data(), n, post.data(), labels.data(), options);
      EXPECT_EQ(0, std::memcmp(post.data(), expected.data(), post.size() * sizeof(float)))
          << k << " trees, " << Describe(options);
      EXPECT_EQ(labels, expected_labels) << k << " trees, " << Describe(options);
    }
  }
  PredictOptions negative;
  negative.num_trees = -1;
  std::vector<float> post(n * f.num_classes);
  try {
    predictor.Predict(g, s.indices.data(), n, post.data(), nullptr, negative);
    ADD_FAILURE() << "a negative tree count was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("predict: num_trees must be >= 0"), std::string::npos) << e.what();
  }
}

// The padded copy covers only the indices' bounding box (plus the window), and the copy and
// compiled nodes are per-thread buffers reused between calls: subsets of the voxels, one
// voxel, alternating grids of other sizes, and each output alone must all stay exact.
TEST(ForestPredict, FastEqualsReferenceOnSubsetsAndReusedBuffers) {
  SplitMix64 rng(5);
  const Forest f = RandomForest(3, 9, 70, 27, rng);
  const VoxelForestPredictor predictor(f);
  const SyntheticScene scenes[2] = {MakeBodyScene(7), MakeBoxScene(70)};
  for (int round = 0; round < 2; ++round) {
    for (const SyntheticScene& s : scenes) {
      const OccupancyView g{s.occupancy.data(), s.size_vox};
      const int64_t n = s.NumOccupied();
      std::vector<std::vector<int32_t>> subsets;
      subsets.push_back({s.indices.begin(), s.indices.begin() + 3});  // one voxel
      subsets.push_back({s.indices.end() - 3, s.indices.end()});      // another, far away
      std::vector<int32_t> middle, corners;
      for (int64_t i = n / 3; i < n / 3 + 700 && i < n; ++i) middle.insert(middle.end(), &s.indices[3 * i], &s.indices[3 * i + 3]);
      subsets.push_back(middle);
      corners = {0, 0, 0, s.size_vox.x() - 1, s.size_vox.y() - 1, s.size_vox.z() - 1};
      subsets.push_back(corners);
      for (const std::vector<int32_t>& idx : subsets) {
        ExpectPredictionsEqualReference(f, predictor, g, idx, /*each_output_alone=*/true);
      }
    }
  }
}

// A class subset gives the same floats as those columns of the full posteriors, for every
// layout and thread count, and belongs to the predictor that made it. The forest is large
// enough (98k leaves, ~12 MB) for the prefetching path.
TEST(ForestPredict, ClassSubsetEqualsThoseColumnsOfTheFullPosteriors) {
  SplitMix64 rng(9);
  const Forest f = RandomForest(3, 15, Forest{}.window_vox, 27, rng);
  const VoxelForestPredictor predictor(f);
  const SyntheticScene s = MakeBodyScene(4);
  const OccupancyView g{s.occupancy.data(), s.size_vox};
  const int64_t n = s.NumOccupied();
  std::vector<float> full(n * f.num_classes), ref(n * f.num_classes);
  std::vector<uint8_t> labels(n), ref_labels(n);
  predictor.Predict(g, s.indices.data(), n, full.data(), labels.data());
  PredictVoxelsReference(f, g, s.indices.data(), n, ref.data(), ref_labels.data());
  EXPECT_EQ(0, std::memcmp(full.data(), ref.data(), full.size() * sizeof(float)));
  EXPECT_EQ(labels, ref_labels);
  const std::vector<std::vector<int>> subsets = {{0}, {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13},
                                                 {2, 5, 17, 18, 19, 20, 21, 22, 23, 24, 25, 26}};
  for (const std::vector<int>& classes : subsets) {
    const ClassSubset subset(predictor, classes);
    const int k = subset.num_classes();
    for (const PredictOptions& options : EveryPredictOption()) {
      std::vector<float> part(n * k, -1.0f);
      predictor.Predict(g, s.indices.data(), n, subset, part.data(), options);
      bool same = true;
      for (int64_t i = 0; i < n; ++i) {
        for (int c = 0; c < k; ++c) same &= std::memcmp(&part[i * k + c], &full[i * f.num_classes + classes[c]], 4) == 0;
      }
      EXPECT_TRUE(same) << k << " classes, " << Describe(options);
    }
  }
  EXPECT_THROW(ClassSubset(predictor, {}), std::invalid_argument);
  EXPECT_THROW(ClassSubset(predictor, {3, 27}), std::invalid_argument);
  EXPECT_THROW(ClassSubset(predictor, {5, 2}), std::invalid_argument);  // not increasing
  const VoxelForestPredictor other(f);
  const ClassSubset foreign(other, {1, 2});
  std::vector<float> out(n * 2);
  EXPECT_THROW(predictor.Predict(g, s.indices.data(), n, foreign, out.data()), std::invalid_argument);
}

TEST(ForestPredict, ChecksItsInputs) {
  SplitMix64 rng(1);
  Forest f;
  f.num_classes = 3;
  f.trees.push_back(RandomTree(2, 70, 3, rng));
  VoxelForestPredictor p(f);
  std::vector<uint8_t> occ(8, 1);
  const OccupancyView g{occ.data(), {2, 2, 2}};
  std::vector<int32_t> bad{0, 0, 2};
  std::vector<float> post(3);
  std::vector<uint8_t> labels(1);
  EXPECT_THROW(p.Predict(g, bad.data(), 1, post.data(), labels.data()), std::invalid_argument);
  EXPECT_THROW(PredictVoxelsReference(f, g, bad.data(), 1, post.data(), labels.data()), std::invalid_argument);
  const OccupancyView empty{occ.data(), {0, 2, 2}};
  std::vector<int32_t> ok{0, 0, 0};
  EXPECT_THROW(p.Predict(empty, ok.data(), 1, post.data(), labels.data()), std::invalid_argument);
  p.Predict(g, ok.data(), 0, nullptr, nullptr);  // nothing to do is fine
  EXPECT_THROW(p.Predict(g, ok.data(), 1, nullptr, nullptr), std::invalid_argument);  // something to do, nowhere to put it
  EXPECT_THROW(p.Predict(g, ok.data(), 1, post.data(), labels.data(), {1, static_cast<GridLayout>(7)}),
               std::invalid_argument);
  Forest broken = f;
  broken.trees[0].nodes[0].left = 0;  // a cycle
  EXPECT_THROW(VoxelForestPredictor{broken}, std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::forest
