#include "voxmocap/forest/trainer.h"

#include <cmath>
#include <sstream>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/core/check.h"

namespace voxmocap::forest {

Forest TrainVoxelForest(const std::vector<VoxelTrainingFrame>& frames, const TrainConfig& config,
                        const ProgressFn& progress) {
  config.Validate();
  ValidateTrainingFrames(frames, config.num_classes);
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };

  Forest forest;
  forest.feature_kind = VoxelFeatureKind::kKind;
  forest.window_vox = config.window_vox;
  forest.voxel_size_m = config.voxel_size_m;
  forest.num_classes = config.num_classes;
  forest.num_bins = VoxelFeatureKind::kNumBins;
  forest.params_per_node = VoxelFeatureKind::kParamsPerNode;
  forest.part_table_json = BodyTablesToJson();
  forest.training_config_json = config.ToJson();
  forest.provenance_json = "{}";

  VoxelFeatureKind kind(frames, config.window_vox);
  for (int t = 0; t < config.num_trees; ++t) {
    // Each tree draws its own subsample of every frame (paper: 15%), so trees differ in data
    // as well as in features.
    const uint64_t tree_seed = MixSeed(config.seed, static_cast<uint64_t>(t));
    kind.BuildSamples(config.subsample_fraction, MixSeed(tree_seed, 0xF7A3E5ull));
    detail::TreeTrainer<VoxelFeatureKind> trainer(kind, config, tree_seed);
    auto level_done = [&](int depth, int64_t nodes, int64_t samples, int64_t tree_nodes) {
      if (!progress) return;
      TrainProgress p;
      p.tree = t;
      p.num_trees = config.num_trees;
      p.depth = depth;
      p.level_nodes = nodes;
      p.level_samples = samples;
      p.tree_nodes = tree_nodes;
      p.elapsed_s = elapsed();
      p.fraction = (t + std::min(1.0, (depth + 1.0) / (config.max_depth + 1.0))) / config.num_trees;
      std::ostringstream line;
      line << "forest: tree " << t + 1 << "/" << config.num_trees << " depth " << depth << ": " << nodes
           << " nodes, " << samples << " samples, " << tree_nodes << " nodes in tree, " << p.elapsed_s << " s";
      p.message = line.str();
      progress(p);
    };
    forest.trees.push_back(trainer.Train(level_done));
  }
  forest.Validate();
  return forest;
}

}  // namespace voxmocap::forest
