// The voxel feature (paper, eq. 1): five Boolean occupancy tests at integer offsets
// Delta_1..Delta_5 from the voxel, packed into a 5-bit code, bit i-1 = V(v + Delta_i).
// (The paper writes sum 2^i V(v + Delta_i), i = 1..5, which is the same code shifted by one;
// 0..31 is what the bins want.) A probe outside the grid reads as empty: the grid is padded
// around the person, so outside is where nobody is.
//
// Offsets are drawn uniformly per component in [-window/2, +window/2] (integer division):
// the paper's "maximal offset" of 70 cm at 1 cm voxels is a 70-voxel window, i.e. up to 35
// voxels either way on each axis. A cube, not a ball: per-axis bounds keep the draw uniform
// and cheap, and the fast inference layout pads each side by the largest component.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/forest/forest.h"
#include "voxmocap/forest/random.h"

namespace voxmocap::forest {

// An occupancy grid as the carver writes it: (nx, ny, nz) bytes, x slowest, z fastest,
// non-zero = occupied. A view: the caller keeps the bytes alive.
struct OccupancyView {
  const uint8_t* data = nullptr;
  Eigen::Vector3i size_vox = Eigen::Vector3i::Zero();
  // The grid index that position tests measure from (PositionReference in heading.h).
  // Only a model with position tests reads it, and it refuses a view without one.
  bool has_reference = false;
  Eigen::Vector3i reference_vox = Eigen::Vector3i::Zero();
  // When set, the columns are not laid out in order: column (x, y)'s nz bytes start at
  // data + columns[x * ny + y], or the column is empty where that is negative (a turned
  // carving read from the carving it was turned from, TurnedColumns in carve/heading.h).
  // Only the predictor's copied layouts read such a view; Occupied does not (Validate's
  // `dense_only` refuses it where that is read).
  const int64_t* columns = nullptr;

  bool Occupied(int x, int y, int z) const {
    // One unsigned compare per axis also rejects negative coordinates. Branch-free: whether
    // a random probe leaves the grid is unpredictable, and a mispredicted branch costs more
    // than the load, so an outside probe reads voxel 0 and is masked off.
    const bool inside = (static_cast<unsigned>(x) < static_cast<unsigned>(size_vox.x())) &
                        (static_cast<unsigned>(y) < static_cast<unsigned>(size_vox.y())) &
                        (static_cast<unsigned>(z) < static_cast<unsigned>(size_vox.z()));
    const int64_t i = (static_cast<int64_t>(x) * size_vox.y() + y) * size_vox.z() + z;
    return inside & (data[inside ? i : 0] != 0);
  }
  // Throws std::invalid_argument for a null pointer or a non-positive size, and with
  // dense_only for a view of mapped columns.
  void Validate(const char* what, bool dense_only = false) const;

  // The first byte of column (x, y), or nullptr for an empty mapped column.
  const uint8_t* Column(int x, int y) const {
    const int64_t c = static_cast<int64_t>(x) * size_vox.y() + y;
    if (columns == nullptr) return data + c * size_vox.z();
    return columns[c] < 0 ? nullptr : data + columns[c];
  }
};

// The feature's definition, used by training and by the reference inference (the fast
// inference is tested against the latter). d holds (dx, dy, dz) of Delta_1..Delta_5.
template <typename Offset>
inline int VoxelCode(const OccupancyView& grid, int x, int y, int z, const Offset* d) {
  int code = 0;
  for (int i = 0; i < kVoxelFeatureTests; ++i) {
    code |= static_cast<int>(grid.Occupied(x + static_cast<int>(d[3 * i]), y + static_cast<int>(d[3 * i + 1]),
                                           z + static_cast<int>(d[3 * i + 2])))
            << i;
  }
  return code;
}

// A split node's bin for voxel (x, y, z): the occupancy code, or for a position test
// (test == kPositionTest, params (axis, lo, shift)) the position bin. The definition that
// training and the reference inference share.
inline int VoxelBin(const OccupancyView& grid, int x, int y, int z, uint8_t test, const float* params) {
  if (test != kPositionTest) return VoxelCode(grid, x, y, z, params);
  const int axis = static_cast<int>(params[0]);
  const int v[3] = {x, y, z};
  return PositionBin(v[axis] - grid.reference_vox[axis], static_cast<int>(params[1]), static_cast<int>(params[2]));
}

// One training frame from the caller: its occupancy grid and the voxels to learn from
// (indices (N, 3) int32 into the grid, each occupied) with their part labels (N uint8).
// Views: nothing is copied. Position tests (TrainConfig::position_share > 0) need the
// occupancy's reference.
struct VoxelTrainingFrame {
  OccupancyView occupancy;
  const int32_t* indices = nullptr;
  const uint8_t* labels = nullptr;
  int64_t num_voxels = 0;
  // The frame is the reflection x -> nx - 1 - x of occupancy and indices (labels and the
  // position reference are the reflected frame's already): mirrored training frames share
  // the grid and indices of their original instead of copying them.
  bool mirror_x = false;
};

// Throws std::invalid_argument naming the frame and voxel: empty list, bad grid, an index
// outside the grid or on an empty voxel, a label >= num_classes.
// With needs_reference, a frame without a position reference is refused too.
void ValidateTrainingFrames(const std::vector<VoxelTrainingFrame>& frames, int num_classes,
                            bool needs_reference = false);

// An occupancy grid packed to one bit per voxel, z fastest in 64-bit words. Training probes
// hundreds of grids at random: packed, they are 8x smaller and far more of them stay in
// the caches, which is what training speed is bound by.
class OccupancyBits {
 public:
  // mirror_x: pack the grid reflected along x (x -> nx - 1 - x).
  explicit OccupancyBits(const OccupancyView& grid, bool mirror_x = false);

  bool Occupied(int x, int y, int z) const {
    // Branch-free, as OccupancyView::Occupied: an outside probe reads word 0 and is masked off.
    const bool inside = (static_cast<unsigned>(x) < static_cast<unsigned>(size_.x())) &
                        (static_cast<unsigned>(y) < static_cast<unsigned>(size_.y())) &
                        (static_cast<unsigned>(z) < static_cast<unsigned>(size_.z()));
    const int64_t w = (static_cast<int64_t>(x) * size_.y() + y) * words_per_column_ + (z >> 6);
    return inside & static_cast<bool>((words_[inside ? w : 0] >> (z & 63)) & 1u);
  }

 private:
  Eigen::Vector3i size_;
  int64_t words_per_column_;
  std::vector<uint64_t> words_;
};

// The voxel feature as the trainer sees a feature kind (see trainer.h for the contract):
// it owns the sample set (the voxels drawn from the frames), draws candidates and
// evaluates them to bins.
class VoxelFeatureKind {
 public:
  static constexpr FeatureKind kKind = FeatureKind::kVoxelOccupancy5;
  static constexpr int kNumBins = kVoxelNumBins;
  static constexpr int kParamsPerNode = kVoxelParamsPerNode;
  static constexpr bool kCategorical = true;  // subset tests apply to the code

  // An occupancy code (axis < 0: the five offsets d) or a position test (axis 0..2, d[0] = lo,
  // d[1] = shift).
  struct Candidate {
    std::array<int16_t, kVoxelParamsPerNode> d;
    int8_t axis = -1;
  };

  // position_share: the chance that a candidate is a position test.
  VoxelFeatureKind(const std::vector<VoxelTrainingFrame>& frames, int window_vox, double position_share = 0.0,
                   double voxel_size_m = 0.01);

  // Draws round(fraction * N_f) voxels of each frame f (at least one), in frame order.
  void BuildSamples(double fraction, uint64_t seed);
  size_t NumSamples() const { return samples_.size(); }
  const uint8_t* Labels() const { return labels_.data(); }

  Candidate Draw(SplitMix64& rng) const {
    Candidate c;
    // Without position tests no extra draw, so that such models keep their bytes.
    if (position_share_ > 0 && rng.Uniform() < position_share_) return DrawPosition(rng);
    for (auto& v : c.d) v = static_cast<int16_t>(rng.Between(-half_window_, half_window_));
    return c;
  }

  // The Node::test that a split on this candidate records, given the family that chose it.
  static uint8_t TestOf(const Candidate& c, TestFamily family) {
    return c.axis >= 0 ? kPositionTest : static_cast<uint8_t>(family);
  }

  // bins[k] = code (or position bin) of sample ids[k].
  void Evaluate(const Candidate& c, const uint32_t* ids, size_t n, uint8_t* bins) const {
    if (c.axis >= 0) {
      for (size_t k = 0; k < n; ++k) {
        const Sample& s = samples_[ids[k]];
        const int v[3] = {s.x, s.y, s.z};
        bins[k] = static_cast<uint8_t>(PositionBin(v[c.axis] - references_[s.frame][c.axis], c.d[0], c.d[1]));
      }
      return;
    }
    for (size_t k = 0; k < n; ++k) {
      const Sample& s = samples_[ids[k]];
      const OccupancyBits& grid = bits_[s.frame];
      int code = 0;
      for (int i = 0; i < kVoxelFeatureTests; ++i) {
        code |= static_cast<int>(grid.Occupied(s.x + c.d[3 * i], s.y + c.d[3 * i + 1], s.z + c.d[3 * i + 2])) << i;
      }
      bins[k] = static_cast<uint8_t>(code);  // = VoxelCode on the byte grid (tested)
    }
  }

  // The split node's parameters: the offsets (the test lives in Node::left_bins).
  void WriteParams(const Candidate& c, float* params) const {
    if (c.axis >= 0) {
      std::fill(params, params + kParamsPerNode, 0.0f);
      params[0] = static_cast<float>(c.axis);
      params[1] = static_cast<float>(c.d[0]);
      params[2] = static_cast<float>(c.d[1]);
      return;
    }
    for (int k = 0; k < kParamsPerNode; ++k) params[k] = static_cast<float>(c.d[k]);
  }

 private:
  Candidate DrawPosition(SplitMix64& rng) const;

  struct Sample {
    uint32_t frame;
    int32_t x, y, z;
  };
  const std::vector<VoxelTrainingFrame>& frames_;
  std::vector<OccupancyBits> bits_;  // frames_' grids, packed
  std::vector<Eigen::Vector3i> references_;  // per frame
  int half_window_;
  double position_share_;
  double voxels_per_m_;
  std::vector<Sample> samples_;
  std::vector<uint8_t> labels_;
};

}  // namespace voxmocap::forest
