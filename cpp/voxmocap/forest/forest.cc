#include "voxmocap/forest/forest.h"

#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

namespace voxmocap::forest {

const char* FeatureKindName(FeatureKind kind) {
  switch (kind) {
    case FeatureKind::kVoxelOccupancy5:
      return "voxel_occupancy5";
    case FeatureKind::kDepthPixel:
      return "depth_pixel";
  }
  return "unknown";
}

const char* TestFamilyName(TestFamily family) {
  switch (family) {
    case TestFamily::kThreshold:
      return "threshold";
    case TestFamily::kSubset:
      return "subset";
  }
  return "unknown";
}

TestFamily TestFamilyFromName(const std::string& name) {
  if (name == "threshold") return TestFamily::kThreshold;
  if (name == "subset") return TestFamily::kSubset;
  VOXMOCAP_CHECK(false, "test_family: expected \"threshold\" or \"subset\", got \"" << name << "\"");
  return TestFamily::kSubset;
}

namespace {

bool KnownKind(FeatureKind kind) { return kind == FeatureKind::kVoxelOccupancy5 || kind == FeatureKind::kDepthPixel; }

}  // namespace

void Forest::Validate() const {
  VOXMOCAP_CHECK(KnownKind(feature_kind), "forest: unknown feature kind " << static_cast<uint32_t>(feature_kind));
  const bool pixel = feature_kind == FeatureKind::kDepthPixel;
  const int want_bins = pixel ? kPixelNumBins : kVoxelNumBins;
  const int want_params = pixel ? kPixelParamsPerNode : kVoxelParamsPerNode;
  VOXMOCAP_CHECK(num_bins == want_bins, "forest: the " << FeatureKindName(feature_kind) << " feature has "
                                                        << want_bins << " bins, got " << num_bins);
  VOXMOCAP_CHECK(params_per_node == want_params,
                 "forest: the " << FeatureKindName(feature_kind) << " feature has " << want_params
                                << " parameters a node, got " << params_per_node);
  if (pixel) {
    VOXMOCAP_CHECK(std::isfinite(pixel_max_offset_px_m) && pixel_max_offset_px_m > 0 &&
                       pixel_max_offset_px_m <= kMaxPixelOffsetPxM,
                   "forest: pixel_max_offset_px_m must be in (0, " << kMaxPixelOffsetPxM << "], got "
                                                                   << pixel_max_offset_px_m);
    VOXMOCAP_CHECK(std::isfinite(pixel_background_m) && pixel_background_m > 0 && pixel_background_m <= 1000,
                   "forest: pixel_background_m must be in (0, 1000], got " << pixel_background_m);
  } else {
    VOXMOCAP_CHECK(window_vox >= 1 && window_vox <= kMaxWindowVox,
                   "forest: window_vox must be in [1, " << kMaxWindowVox << "], got " << window_vox);
    VOXMOCAP_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0,
                   "forest: voxel_size_m must be positive, got " << voxel_size_m);
  }
  VOXMOCAP_CHECK(num_classes >= 1 && num_classes <= 256, "forest: num_classes must be in [1, 256], got "
                                                             << num_classes);
  VOXMOCAP_CHECK(!trees.empty() && trees.size() <= static_cast<size_t>(kMaxTrees),
                 "forest: number of trees must be in [1, " << kMaxTrees << "], got " << trees.size());
  const int half = window_vox / 2;
  for (size_t t = 0; t < trees.size(); ++t) {
    const Tree& tree = trees[t];
    const size_t n = tree.nodes.size();
    VOXMOCAP_CHECK(n >= 1 && n <= static_cast<size_t>(std::numeric_limits<int32_t>::max() - 1),
                   "forest: tree " << t << " has " << n << " nodes");
    VOXMOCAP_CHECK(tree.params.size() == n * params_per_node,
                   "forest: tree " << t << " has " << tree.params.size() << " parameters for " << n << " nodes");
    VOXMOCAP_CHECK(tree.leaf_posteriors.size() % num_classes == 0,
                   "forest: tree " << t << " posterior table is not a whole number of rows");
    const int64_t num_leaves = tree.NumLeaves(num_classes);
    VOXMOCAP_CHECK(num_leaves >= 1, "forest: tree " << t << " has no leaves");
    // Children come after their parent, so one pass both checks that every node has exactly
    // one parent (a tree, reachable from the root, no cycles) and computes its depth.
    std::vector<int32_t> depth(n, -1);
    std::vector<uint8_t> leaf_used(static_cast<size_t>(num_leaves), 0);
    depth[0] = 0;
    for (size_t i = 0; i < n; ++i) {
      const Node& node = tree.nodes[i];
      VOXMOCAP_CHECK(depth[i] >= 0, "forest: tree " << t << " node " << i << " has no parent");
      VOXMOCAP_CHECK(node.test <= static_cast<uint8_t>(TestFamily::kSubset) || (node.test == kPositionTest && !pixel),
                     "forest: tree " << t << " node " << i << " has unknown test " << int{node.test});
      const float* p = &tree.params[i * params_per_node];
      if (node.leaf >= 0) {
        VOXMOCAP_CHECK(node.left == -1, "forest: tree " << t << " node " << i << " is both a leaf and a split");
        VOXMOCAP_CHECK(node.leaf < num_leaves, "forest: tree " << t << " node " << i << " has leaf row "
                                                                << node.leaf << " of " << num_leaves);
        VOXMOCAP_CHECK(!leaf_used[node.leaf], "forest: tree " << t << " leaf row " << node.leaf << " used twice");
        leaf_used[node.leaf] = 1;
        for (int k = 0; k < params_per_node; ++k) {
          VOXMOCAP_CHECK(p[k] == 0.0f, "forest: tree " << t << " leaf node " << i << " has parameters");
        }
      } else {
        VOXMOCAP_CHECK(node.leaf == -1, "forest: tree " << t << " node " << i << " has leaf row " << node.leaf);
        VOXMOCAP_CHECK(node.left > static_cast<int64_t>(i) && static_cast<size_t>(node.left) + 1 < n,
                       "forest: tree " << t << " node " << i << " has child index " << node.left << " (of " << n
                                       << " nodes)");
        VOXMOCAP_CHECK(depth[node.left] == -1 && depth[node.left + 1] == -1,
                       "forest: tree " << t << " node " << node.left << " has two parents");
        VOXMOCAP_CHECK(depth[i] + 1 <= kMaxTreeDepth, "forest: tree " << t << " is deeper than " << kMaxTreeDepth);
        depth[node.left] = depth[node.left + 1] = depth[i] + 1;
        if (pixel) {
          for (int k = 0; k < 4; ++k) {
            VOXMOCAP_CHECK(std::isfinite(p[k]) && std::fabs(p[k]) <= pixel_max_offset_px_m * (1 + 1e-6),
                           "forest: tree " << t << " node " << i << " offset " << p[k] << " is not within +-"
                                           << pixel_max_offset_px_m << " pixel metres");
          }
          VOXMOCAP_CHECK(std::isfinite(p[4]), "forest: tree " << t << " node " << i << " threshold is not finite");
        }
        if (node.test == kPositionTest) {
          VOXMOCAP_CHECK((p[0] == 0 || p[0] == 1 || p[0] == 2) && p[1] == std::floor(p[1]) &&
                             std::fabs(p[1]) <= kMaxPositionOrigin && p[2] == std::floor(p[2]) && p[2] >= 0 &&
                             p[2] <= kMaxPositionShift,
                         "forest: tree " << t << " node " << i << " has a position test with axis " << p[0]
                                         << ", origin " << p[1] << ", shift " << p[2]);
          for (int k = 3; k < params_per_node; ++k) {
            VOXMOCAP_CHECK(p[k] == 0.0f, "forest: tree " << t << " node " << i << " position test has stray parameters");
          }
          continue;
        }
        for (int k = 0; k < params_per_node && !pixel; ++k) {
          VOXMOCAP_CHECK(p[k] == std::floor(p[k]) && std::fabs(p[k]) <= half,
                         "forest: tree " << t << " node " << i << " offset " << p[k] << " is not an integer within "
                                         << "+-" << half);
        }
      }
    }
    for (int64_t l = 0; l < num_leaves; ++l) {
      VOXMOCAP_CHECK(leaf_used[l], "forest: tree " << t << " leaf row " << l << " belongs to no node");
      const float* row = &tree.leaf_posteriors[l * num_classes];
      double sum = 0;
      for (int c = 0; c < num_classes; ++c) {
        VOXMOCAP_CHECK(std::isfinite(row[c]) && row[c] >= 0 && row[c] <= 1,
                       "forest: tree " << t << " leaf " << l << " posterior " << row[c] << " is not in [0, 1]");
        sum += row[c];
      }
      VOXMOCAP_CHECK(std::fabs(sum - 1.0) < 1e-3, "forest: tree " << t << " leaf " << l << " posterior sums to " << sum);
    }
  }
}

bool Forest::UsesPosition() const {
  for (const Tree& tree : trees) {
    for (const Node& node : tree.nodes) {
      if (node.leaf < 0 && node.test == kPositionTest) return true;
    }
  }
  return false;
}

int Forest::MaxDepth() const {
  int deepest = 0;
  for (const Tree& tree : trees) {
    std::vector<int> depth(tree.nodes.size(), 0);
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
      const Node& node = tree.nodes[i];
      if (node.left >= 0 && static_cast<size_t>(node.left) + 1 < tree.nodes.size()) {
        depth[node.left] = depth[node.left + 1] = depth[i] + 1;
      }
      deepest = std::max(deepest, depth[i]);
    }
  }
  return deepest;
}

int64_t Forest::NumNodes() const {
  int64_t n = 0;
  for (const Tree& t : trees) n += static_cast<int64_t>(t.nodes.size());
  return n;
}

int64_t Forest::NumLeaves() const {
  int64_t n = 0;
  for (const Tree& t : trees) n += t.NumLeaves(num_classes);
  return n;
}

void TrainConfig::Validate() const {
  VOXMOCAP_CHECK(num_trees >= 1 && num_trees <= kMaxTrees, "num_trees must be in [1, " << kMaxTrees << "], got "
                                                                                        << num_trees);
  VOXMOCAP_CHECK(max_depth >= 0 && max_depth <= kMaxTreeDepth,
                 "max_depth must be in [0, " << kMaxTreeDepth << "], got " << max_depth);
  VOXMOCAP_CHECK(num_candidates >= 1 && num_candidates <= 1000000,
                 "num_candidates must be in [1, 1e6], got " << num_candidates);
  VOXMOCAP_CHECK(min_samples_leaf >= 1, "min_samples_leaf must be >= 1, got " << min_samples_leaf);
  VOXMOCAP_CHECK(max_split_samples >= 2 && max_split_samples <= (1 << 24),
                 "max_split_samples must be in [2, 2^24], got " << max_split_samples);
  VOXMOCAP_CHECK(level_split_samples >= 0, "level_split_samples must be >= 0 (0 = no limit), got " << level_split_samples);
  VOXMOCAP_CHECK(window_vox >= 1 && window_vox <= kMaxWindowVox,
                 "window_vox must be in [1, " << kMaxWindowVox << "], got " << window_vox);
  VOXMOCAP_CHECK(std::isfinite(position_share) && position_share >= 0 && position_share <= 1,
                 "position_share must be in [0, 1], got " << position_share);
  VOXMOCAP_CHECK(test_family == TestFamily::kThreshold || test_family == TestFamily::kSubset,
                 "test_family: unknown value " << int{static_cast<uint8_t>(test_family)});
  VOXMOCAP_CHECK(std::isfinite(subsample_fraction) && subsample_fraction > 0 && subsample_fraction <= 1,
                 "subsample_fraction must be in (0, 1], got " << subsample_fraction);
  VOXMOCAP_CHECK(std::isfinite(min_gain_nats) && min_gain_nats >= 0, "min_gain_nats must be >= 0, got "
                                                                         << min_gain_nats);
  VOXMOCAP_CHECK(num_classes >= 2 && num_classes <= 256, "num_classes must be in [2, 256], got " << num_classes);
  VOXMOCAP_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0, "voxel_size_m must be positive, got "
                                                                      << voxel_size_m);
  CheckThreadCount(num_threads, "num_threads");
}

std::string TrainConfig::ToJson() const {
  nlohmann::ordered_json j;
  j["num_trees"] = num_trees;
  j["max_depth"] = max_depth;
  j["num_candidates"] = num_candidates;
  j["min_samples_leaf"] = min_samples_leaf;
  j["max_split_samples"] = max_split_samples;
  j["level_split_samples"] = level_split_samples;
  j["window_vox"] = window_vox;
  // Only when used, so that a model of the paper's feature alone keeps its bytes.
  if (position_share > 0) j["position_share"] = position_share;
  j["test_family"] = TestFamilyName(test_family);
  j["subsample_fraction"] = subsample_fraction;
  j["min_gain_nats"] = min_gain_nats;
  j["seed"] = seed;
  j["num_classes"] = num_classes;
  j["voxel_size_m"] = voxel_size_m;
  return j.dump();
}

}  // namespace voxmocap::forest
