// The random decision forest (paper, section IV.B): the model, its training configuration
// and its validation. Training is in trainer.h, inference in predict.h, the file in model_io.h.
//
// A model is independent of the feature kind in its shape: every split node holds the
// feature's parameters (params_per_node floats, whose meaning the kind defines) and a test
// on the feature's small bin (0..num_bins-1). Categorical kinds (the voxel code) store the
// test as the set of bins that go left; a threshold test tau is the set {0..tau-1}, so
// inference has one rule for both test families. A continuous kind (the depth-pixel
// feature of Shotton et al., a later issue) keeps its threshold in its params instead.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/core/body_model_tables.h"

namespace voxmocap::forest {

enum class FeatureKind : uint32_t {
  kVoxelOccupancy5 = 1,  // paper eq. 1: five occupancy tests at voxel offsets -> 5-bit code
  kDepthPixel = 2,       // Shotton et al. 2011: d(x + u/d(x)) - d(x + v/d(x)) on foreground depth
};

// How a split node tests its feature's bin.
enum class TestFamily : uint8_t {
  kThreshold = 0,  // bin < tau goes left (the paper's test on the code)
  kSubset = 1,     // bin in a learned subset goes left (categorical kinds only)
};

const char* FeatureKindName(FeatureKind kind);
const char* TestFamilyName(TestFamily family);
// Inverse of TestFamilyName ("threshold", "subset"); throws std::invalid_argument.
TestFamily TestFamilyFromName(const std::string& name);

// The voxel feature's parameters: five offsets (dx, dy, dz) in voxels.
constexpr int kVoxelFeatureTests = 5;
constexpr int kVoxelParamsPerNode = 3 * kVoxelFeatureTests;
constexpr int kVoxelNumBins = 1 << kVoxelFeatureTests;  // 32 codes
// Offsets are stored as int8 in the fast inference layout, so the window is bounded.
constexpr int kMaxWindowVox = 254;
// The depth-pixel feature's parameters (pixel_feature.h): offsets u = (ux, uy), v = (vx, vy) in
// pixel metres, then the split's threshold in metres. Its value is binned against 31 ordered
// candidate thresholds, so 32 bins.
constexpr int kPixelParamsPerNode = 5;
constexpr int kPixelNumBins = 32;
constexpr double kMaxPixelOffsetPxM = 100000.0;
// Deeper than this is a corrupt file, not a model (the paper tests up to 100).
constexpr int kMaxTreeDepth = 256;
constexpr int kMaxTrees = 1024;

// The position test of the voxel kind, beside the paper's occupancy code: the bin is the
// voxel's position along one axis of the person's frame (x right to left and y back to front
// from the vertical through the carving's pivot, z up from the floor; see PositionReference),
// in 32 steps of 2^shift voxels from lo, clamped at both ends. The occupancy code is
// translation invariant and sees 35 cm either way, which cannot tell a left foot from a
// right one when the legs are in line, or a hand at the thigh from the thigh; where on the
// body a voxel lies can. A node of this test stores (axis, lo, shift) in its first three
// params (the rest 0) and Node::test = kPositionTest; left_bins as for the code.
constexpr uint8_t kPositionTest = 2;
constexpr int kPositionNumBins = 32;
constexpr int kMaxPositionShift = 4;      // bins of 1..16 voxels
constexpr int kMaxPositionOrigin = 4096;  // |lo| in voxels

// The bin of a voxel at `coord` (voxels from the reference along the node's axis).
inline int PositionBin(int coord, int lo, int shift) {
  const int b = (coord - lo) >> shift;  // arithmetic shift: floor for negatives too
  return b < 0 ? 0 : (b >= kPositionNumBins ? kPositionNumBins - 1 : b);
}

struct Node {
  int32_t left = -1;       // split: index of the left child; the right child is left + 1. Leaf: -1
  int32_t leaf = -1;       // leaf: row of Tree::leaf_posteriors. Split: -1
  uint32_t left_bins = 0;  // split of a categorical kind: bit b set = bin b goes left
  // The TestFamily that chose this split on the feature's bin (a record; inference reads
  // left_bins), or kPositionTest: the voxel kind's split on the voxel's position instead.
  uint8_t test = 0;
};

struct Tree {
  std::vector<Node> nodes;             // nodes[0] is the root; breadth-first, children after parents
  std::vector<float> params;           // nodes.size() * params_per_node; zeros for leaves
  std::vector<float> leaf_posteriors;  // num_leaves * num_classes, each row a normalised histogram

  int64_t NumLeaves(int num_classes) const {
    return num_classes > 0 ? static_cast<int64_t>(leaf_posteriors.size()) / num_classes : 0;
  }
};

struct Forest {
  FeatureKind feature_kind = FeatureKind::kVoxelOccupancy5;
  int32_t window_vox = 70;      // offsets lie in [-window_vox/2, +window_vox/2] per axis
  double voxel_size_m = 0.01;   // the grid the model was trained on
  int32_t num_classes = kNumParts;
  int32_t num_bins = kVoxelNumBins;
  int32_t params_per_node = kVoxelParamsPerNode;
  // The depth-pixel kind only (0 for the voxel kind, and not in a voxel model's file): offsets
  // lie in [-max, +max] pixel metres per component; probes off the image or off the person read
  // background_m. window_vox and voxel_size_m mean nothing for that kind (0).
  double pixel_max_offset_px_m = 0.0;
  double pixel_background_m = 0.0;
  std::string part_table_json;       // BodyTablesToJson() of the build that trained it
  std::string training_config_json;  // TrainConfig (without thread count), JSON object
  std::string provenance_json;       // what the caller says about the data, JSON object
  std::vector<Tree> trees;

  // Throws std::invalid_argument naming the first thing wrong: unknown kind, sizes,
  // child and leaf indices (each node has exactly one parent), depth, parameters outside
  // the window, posteriors that are not normalised histograms.
  void Validate() const;
  // Whether any split tests positions (kPositionTest): then inference needs each grid's
  // position reference.
  bool UsesPosition() const;
  int MaxDepth() const;  // of the deepest leaf; the root alone is depth 0
  int64_t NumNodes() const;
  int64_t NumLeaves() const;
};

struct TrainConfig {
  int num_trees = 3;            // paper: 3 (16 is better but slow)
  int max_depth = 20;           // paper: 50; 20 trains and runs faster
  int num_candidates = 1500;    // fresh random features per node (paper: 1500)
  int min_samples_leaf = 5;     // a split leaving fewer on either side is refused
  int max_split_samples = 10000;  // a node chooses its split on at most this many of its samples
  // The nodes of one level choose their splits on at most this many samples in all (0 = no
  // limit): a node gets its share of the budget, at least kMinSplitSubset (trainer.h). Deep
  // levels otherwise cost every sample x every candidate, which makes 10^7 samples impractical.
  int64_t level_split_samples = 2000000;
  int window_vox = 70;          // paper's 70 cm maximal offset at 1 cm voxels
  // The share of each node's candidates that are position tests (kPositionTest) instead of
  // occupancy codes; 0 = the paper's feature alone. Needs every frame's position reference.
  double position_share = 0.0;
  TestFamily test_family = TestFamily::kSubset;
  double subsample_fraction = 0.15;  // of each frame's training voxels, per tree (paper: 15%)
  double min_gain_nats = 1e-6;  // a node whose best split gains less becomes a leaf
  uint64_t seed = 0;
  int num_classes = kNumParts;
  double voxel_size_m = 0.01;   // recorded in the model
  int num_threads = 0;          // 0 = every core; does not change the result

  void Validate() const;
  // JSON object of every field but num_threads (so that the model's bytes do not depend on it).
  std::string ToJson() const;
};

}  // namespace voxmocap::forest
