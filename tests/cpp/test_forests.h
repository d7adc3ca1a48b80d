// A forest for tests that need one of the body-part table without training: full trees of
// random tests whose leaves each lean to one part, so that every joint gets voxels of some
// weight. Its answers are compared between routes through the same stages, never judged.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/random.h"

namespace voxmocap::testing {

inline forest::Tree LeaningTree(int depth, int num_classes, forest::SplitMix64& rng) {
  forest::Tree t;
  const int num_nodes = (1 << (depth + 1)) - 1;
  t.nodes.resize(num_nodes);
  t.params.assign(static_cast<size_t>(num_nodes) * forest::kVoxelParamsPerNode, 0.0f);
  for (int i = 0, leaves = 0; i < num_nodes; ++i) {
    if (2 * i + 1 < num_nodes) {
      t.nodes[i].left = 2 * i + 1;
      t.nodes[i].left_bins = static_cast<uint32_t>(rng.Next());
      for (int k = 0; k < forest::kVoxelParamsPerNode; ++k) {
        t.params[static_cast<size_t>(i) * forest::kVoxelParamsPerNode + k] = static_cast<float>(rng.Between(-10, 10));
      }
      continue;
    }
    t.nodes[i].leaf = leaves++;
    std::vector<float> row(num_classes, 0.02f);
    row[rng.Below(num_classes)] += 1.0f;
    float sum = 0;
    for (float v : row) sum += v;
    for (float v : row) t.leaf_posteriors.push_back(v / sum);
  }
  return t;
}

// Three trees of depth 8; with the JSON fields a model file needs, so it can be saved.
inline forest::Forest LeaningForest(double voxel_size_m = 0.01, int num_classes = kNumParts) {
  forest::SplitMix64 rng(7);
  forest::Forest f;
  f.window_vox = 20;
  f.voxel_size_m = voxel_size_m;
  f.num_classes = num_classes;
  for (int t = 0; t < 3; ++t) f.trees.push_back(LeaningTree(8, num_classes, rng));
  f.part_table_json = BodyTablesToJson();
  f.training_config_json = "{}";
  f.provenance_json = "{}";
  f.Validate();
  return f;
}

}  // namespace voxmocap::testing
