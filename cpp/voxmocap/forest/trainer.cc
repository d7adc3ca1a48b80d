#include "voxmocap/forest/trainer.h"

#include <cmath>
#include <sstream>

#include <nlohmann/json.hpp>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/core/check.h"

namespace voxmocap::forest {

namespace {

// The part of training that does not depend on the feature kind: trees one after the other,
// each on its own subsample, with the progress lines.
template <class Kind>
void TrainTrees(Kind& kind, const TrainConfig& config, const ProgressFn& progress, Forest* forest) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  forest->feature_kind = Kind::kKind;
  forest->num_classes = config.num_classes;
  forest->num_bins = Kind::kNumBins;
  forest->params_per_node = Kind::kParamsPerNode;
  forest->part_table_json = BodyTablesToJson();
  forest->provenance_json = "{}";
  for (int t = 0; t < config.num_trees; ++t) {
    // Each tree draws its own subsample of every frame (paper: 15%), so trees differ in data
    // as well as in features.
    const uint64_t tree_seed = MixSeed(config.seed, static_cast<uint64_t>(t));
    kind.BuildSamples(config.subsample_fraction, MixSeed(tree_seed, 0xF7A3E5ull));
    detail::TreeTrainer<Kind> trainer(kind, config, tree_seed);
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
    forest->trees.push_back(trainer.Train(level_done));
  }
  forest->Validate();
}

}  // namespace

Forest TrainVoxelForest(const std::vector<VoxelTrainingFrame>& frames, const TrainConfig& config,
                        const ProgressFn& progress) {
  config.Validate();
  ValidateTrainingFrames(frames, config.num_classes, config.position_share > 0);
  Forest forest;
  forest.window_vox = config.window_vox;
  forest.voxel_size_m = config.voxel_size_m;
  forest.training_config_json = config.ToJson();
  VoxelFeatureKind kind(frames, config.window_vox, config.position_share, config.voxel_size_m);
  TrainTrees(kind, config, progress, &forest);
  return forest;
}

Forest TrainPixelForest(const std::vector<PixelTrainingImage>& images, const TrainConfig& config_in,
                        const PixelFeatureConfig& pixel_config, const ProgressFn& progress) {
  TrainConfig config = config_in;
  config.test_family = TestFamily::kThreshold;  // ordered bins
  config.Validate();
  pixel_config.Validate();
  ValidatePixelImages(images, config.num_classes);
  Forest forest;
  forest.window_vox = 0;
  forest.voxel_size_m = 0.0;
  forest.pixel_max_offset_px_m = pixel_config.max_offset_px_m;
  forest.pixel_background_m = pixel_config.background_m;
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(config.ToJson());
  j.erase("window_vox");
  j.erase("voxel_size_m");
  j["pixel"] = nlohmann::ordered_json::parse(pixel_config.ToJson());
  forest.training_config_json = j.dump();
  PixelFeatureKind kind(images, pixel_config);
  TrainTrees(kind, config, progress, &forest);
  return forest;
}

}  // namespace voxmocap::forest
