// Fast depth-pixel inference against the reference, exactly; the voxel predictor refuses it.
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/pixel_predict.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/forest/random.h"

namespace voxmocap::forest {
namespace {

// A full random pixel tree: offsets often at the bound, thresholds around the feature's range.
Tree RandomPixelTree(int depth, double max_offset, int num_classes, SplitMix64& rng) {
  Tree t;
  const int num_nodes = (1 << (depth + 1)) - 1;
  t.nodes.resize(num_nodes);
  t.params.assign(static_cast<size_t>(num_nodes) * kPixelParamsPerNode, 0.0f);
  int leaves = 0;
  for (int i = 0; i < num_nodes; ++i) {
    float* p = &t.params[static_cast<size_t>(i) * kPixelParamsPerNode];
    if (2 * i + 1 < num_nodes) {
      t.nodes[i].left = 2 * i + 1;
      for (int k = 0; k < 4; ++k) {
        p[k] = rng.Below(4) == 0 ? static_cast<float>(rng.Below(2) ? max_offset : -max_offset)
                                 : static_cast<float>(rng.Between(-1000, 1000) * max_offset / 1000.0);
      }
      p[4] = static_cast<float>(rng.Between(-300, 300)) / 100.0f;
    } else {
      t.nodes[i].leaf = leaves++;
      std::vector<float> row(num_classes);
      float sum = 0;
      for (float& v : row) sum += (v = static_cast<float>(rng.Below(5)));
      if (sum == 0) row[0] = sum = 1;
      for (float& v : row) t.leaf_posteriors.push_back(v / sum);
    }
  }
  return t;
}

Forest RandomPixelForest(double max_offset, uint64_t seed) {
  SplitMix64 rng(seed);
  Forest f;
  f.feature_kind = FeatureKind::kDepthPixel;
  f.num_bins = kPixelNumBins;
  f.params_per_node = kPixelParamsPerNode;
  f.window_vox = 0;
  f.voxel_size_m = 0;
  f.pixel_max_offset_px_m = max_offset;
  f.pixel_background_m = 10.0;
  f.num_classes = 6;
  for (int t = 0; t < 3; ++t) f.trees.push_back(RandomPixelTree(8, max_offset, f.num_classes, rng));
  f.trees.push_back(RandomPixelTree(0, max_offset, f.num_classes, rng));
  f.Validate();
  return f;
}

TEST(PixelPredict, FastEqualsReference) {
  // A noisy blob of a person on a 160x120 image, with holes, other depths and the image edges.
  const int W = 160, H = 120;
  SplitMix64 rng(5);
  std::vector<uint16_t> depth(W * H);
  std::vector<uint8_t> mask(W * H, 0);
  std::vector<int32_t> pixels;
  for (int r = 0; r < H; ++r) {
    for (int c = 0; c < W; ++c) {
      depth[r * W + c] = static_cast<uint16_t>(rng.Below(8) == 0 ? 0 : 800 + rng.Below(3000));
      const bool body = (c - 60) * (c - 60) + (r - 60) * (r - 60) < 45 * 45 || c < 3 || r > H - 3;
      mask[r * W + c] = body ? 1 : 0;
      if (body && depth[r * W + c] != 0) pixels.insert(pixels.end(), {c, r});
    }
  }
  const PixelImageView im{depth.data(), mask.data(), W, H};
  const int64_t n = static_cast<int64_t>(pixels.size() / 2);
  for (double max_offset : {5.0, 200.0, 2000.0}) {
    const Forest f = RandomPixelForest(max_offset, static_cast<uint64_t>(max_offset));
    std::vector<float> ref(n * f.num_classes);
    std::vector<uint8_t> ref_labels(n);
    PredictPixelsReference(f, im, pixels.data(), n, ref.data(), ref_labels.data());
    const PixelForestPredictor p(f);
    for (int threads : {1, 2}) {
      std::vector<float> post(n * f.num_classes, -1.0f);
      std::vector<uint8_t> labels(n, 255);
      p.Predict(im, pixels.data(), n, post.data(), labels.data(), threads);
      EXPECT_EQ(0, std::memcmp(post.data(), ref.data(), post.size() * sizeof(float))) << max_offset << " " << threads;
      EXPECT_EQ(labels, ref_labels);
    }
  }
}

TEST(PixelPredict, ChecksItsInputsAndKinds) {
  const Forest f = RandomPixelForest(100.0, 1);
  const PixelForestPredictor p(f);
  std::vector<uint16_t> depth{1000, 0, 1000, 1000};
  std::vector<uint8_t> mask{1, 1, 0, 1};
  const PixelImageView im{depth.data(), mask.data(), 2, 2};
  std::vector<float> post(6);
  std::vector<uint8_t> labels(1);
  for (std::vector<int32_t> bad : {std::vector<int32_t>{1, 0}, {0, 1}, {2, 0}, {-1, 0}}) {
    EXPECT_THROW(p.Predict(im, bad.data(), 1, post.data(), labels.data()), std::invalid_argument);
    EXPECT_THROW(PredictPixelsReference(f, im, bad.data(), 1, post.data(), labels.data()), std::invalid_argument);
  }
  EXPECT_THROW(VoxelForestPredictor{f}, std::invalid_argument);
  Forest voxel;
  voxel.num_classes = 2;
  voxel.trees.resize(1);
  voxel.trees[0].nodes.resize(1);
  voxel.trees[0].nodes[0].leaf = 0;
  voxel.trees[0].params.assign(kVoxelParamsPerNode, 0.0f);
  voxel.trees[0].leaf_posteriors = {0.5f, 0.5f};
  EXPECT_THROW(PixelForestPredictor{voxel}, std::invalid_argument);
  // Offsets beyond the model's bound are a corrupt model.
  Forest g = f;
  g.trees[0].params[0] = 1e4f;
  EXPECT_THROW(g.Validate(), std::invalid_argument);
  // A pixel model's file carries its two fields and survives the round trip.
  Forest h = f;
  h.training_config_json = "{}";
  h.part_table_json = "{}";
  h.provenance_json = "{\"joint_offsets_m\": [0.05]}";
  const std::vector<uint8_t> bytes = SerializeForest(h);
  const Forest back = DeserializeForest(bytes.data(), bytes.size());
  EXPECT_EQ(back.pixel_max_offset_px_m, 100.0);
  EXPECT_EQ(back.pixel_background_m, 10.0);
  EXPECT_EQ(SerializeForest(back), bytes);
}

}  // namespace
}  // namespace voxmocap::forest
