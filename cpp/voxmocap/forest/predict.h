// Forest inference on voxels: every given voxel through every tree, posteriors averaged.
//
// The fast predictor copies the occupancy once per call into a layout padded by the
// forest's largest offset on every side, so that no probe needs a bounds check (outside
// the grid reads as the zero padding, the same "empty" as the definition), and turns each
// node's offsets into linear offsets of that layout once per call. Voxels descend 16 at a
// time, interleaved, to hide the latency of each descent's dependent loads. Measured on a
// carved person (tools/bench_forest.py, 100k voxels, 3 trees of depth 20), padded bytes
// beat the bit-packed copy (one load a probe against load, shift and mask; the padded
// person grid is ~3 MB, within L2 + L3) and the bounds-checked view (no copy), so bytes
// are the default; the other two stay selectable for the benchmark.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/voxel_feature.h"

namespace voxmocap::forest {

enum class GridLayout : int {
  kBitPacked = 0,    // padded, 1 bit a voxel
  kPaddedBytes = 1,  // padded, 1 byte a voxel
  kDirect = 2,       // the caller's bytes, bounds-checked probes, no copy
};

struct PredictOptions {
  int num_threads = 0;  // 0 = every core; does not change the result
  GridLayout layout = GridLayout::kPaddedBytes;
};

// The forest compiled for fast inference (nodes of 24 bytes with int8 offsets, all trees
// in one array). Build once per model; Predict is const and may run concurrently.
class VoxelForestPredictor {
 public:
  // Validates the forest (std::invalid_argument), which must be of the voxel kind.
  explicit VoxelForestPredictor(const Forest& forest);

  int num_classes() const { return num_classes_; }
  int num_trees() const { return static_cast<int>(roots_.size()); }
  int pad_vox() const { return pad_; }

  // indices: n voxels (ix, iy, iz) inside the grid (std::invalid_argument otherwise);
  // posteriors: n * num_classes floats, written; labels: n bytes, the argmax (first on ties).
  void Predict(const OccupancyView& grid, const int32_t* indices, int64_t n, float* posteriors, uint8_t* labels,
               const PredictOptions& options = {}) const;

 private:
  struct FastNode {
    int8_t d[kVoxelParamsPerNode];  // (dx, dy, dz) x 5
    uint8_t is_leaf;
    uint32_t left_bins;
    int32_t next;  // split: global index of the left child (right = next + 1); leaf: global leaf row
  };
  static_assert(sizeof(FastNode) == 24, "FastNode is meant to be 24 bytes");

  template <class Grid>
  void Run(const Grid& grid, const int32_t* indices, int64_t n, float* posteriors, uint8_t* labels,
           int threads) const;

  std::vector<FastNode> nodes_;
  std::vector<int32_t> roots_;
  std::vector<float> leaf_posteriors_;
  int num_classes_ = 0;
  int pad_ = 0;
};

// The reference: the definition read straight off the model, voxel by voxel, tree by
// tree. The fast predictor must agree with it exactly.
void PredictVoxelsReference(const Forest& forest, const OccupancyView& grid, const int32_t* indices, int64_t n,
                            float* posteriors, uint8_t* labels);

// Throws std::invalid_argument for a bad grid or an index outside it.
void CheckPredictInputs(const OccupancyView& grid, const int32_t* indices, int64_t n);

}  // namespace voxmocap::forest
