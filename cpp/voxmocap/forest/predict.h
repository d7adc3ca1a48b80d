// Forest inference on voxels: every given voxel through every tree, posteriors averaged.
//
// The fast predictor copies the occupancy once per call into a layout padded by the
// forest's largest offset on every side of the indices' bounding box, so that no probe
// needs a bounds check (outside the grid reads as the zero padding, the same "empty" as
// the definition). The trees are walked node by node: all of a core's voxels start at the
// root, and each split partitions the voxels that reached it between its children, until
// a node that few voxels reach sends them down to their leaves together, one level each a
// turn (predict.cc says why). A split's probe offsets in the layout are worked out when the walk
// reaches it, so nothing is compiled per call. Three kernels partition: a scalar one (any
// layout), an AVX2 one (8 voxels a step, gathers and a permutation table) and an AVX-512
// one (16 a step, gathers and compress), the vector ones for the padded layouts, chosen at
// run time by what the CPU has: the default is the bit-packed copy with the AVX-512 kernel
// where the CPU has it, else padded bytes with the scalar kernel (the AVX2 kernel is slower
// than that, so it runs only when asked for; tools/bench_forest.py measures every
// combination). The bounds-checked
// view (no copy, scalar) is for frames too large for 32-bit offsets. The copy and the
// walk's buffers live in per-thread buffers reused between calls. What was tried and not
// kept is in docs/decisions.md.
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
  // The default: bit-packed for every kernel. On a trained model (tens of MB of nodes and
  // rows) the 8x smaller copy is cheaper to fill and stays in L2, which outweighs the shift
  // and mask a scalar probe costs; only forests small enough to stay in cache (the stand-in
  // of tools/bench_forest.py) are faster on bytes (docs/decisions.md).
  kAuto = 3,
};

// The instruction sets of the vector kernels, best last.
enum class VectorIsa : int {
  kBest = 0,    // the default of this CPU (BestVectorKernelName)
  kAvx2 = 1,    // 8 voxels a step; a permutation table stands in for AVX-512's compress
  kAvx512 = 2,  // 16 voxels a step
};

struct PredictOptions {
  int num_threads = 0;  // 0 = every core; does not change the result
  GridLayout layout = GridLayout::kAuto;
  // A vector kernel for the padded layouts where the CPU has the one asked for (or one
  // below it); false, or a CPU without it: the scalar kernel. No kernel changes the result.
  bool vector_kernel = true;
  // Which vector kernel; one the CPU lacks falls back to the best below it it has.
  VectorIsa vector_isa = VectorIsa::kBest;
  // The first num_trees trees only, their posteriors averaged (0: every tree; more than the
  // forest has: every tree). A cheaper, coarser answer for a caller that needs less than
  // the labels, such as the heading's choice of turn.
  int num_trees = 0;
};

// Whether this CPU runs a vector inference kernel (AVX2 or AVX-512).
bool VectorKernelAvailable();

// The kernel that vector_isa = kBest runs: "avx512" where the CPU has it, else "scalar"
// (the AVX2 kernel loses to the scalar one: it runs only when asked for). The environment
// variable VOXMOCAP_FOREST_KERNEL = avx2 or scalar sets it instead, so that a machine with
// AVX-512 can measure what others run. Read once, at the first call.
const char* BestVectorKernelName();

// One split node as the predictor stores it, independent of any grid: its five probes'
// (dx, dy, dz), or for a position test (axis, lo, shift); the left set; its two children.
struct InferenceSplit {
  int8_t d[kVoxelParamsPerNode];  // (dx, dy, dz) x 5
  bool position;                  // a position test: axis, lo, shift in pos
  int16_t pos[3];
  uint32_t left_bins;
  int32_t child[2];  // global split index, or ~(global leaf row) for a leaf
};

class ClassSubset;
struct LeafTable;

// The forest compiled for fast inference (the split nodes of all trees in one array,
// depth-first so that a left child follows its parent; leaves only as posterior rows).
// Build once per model; Predict is const and may run concurrently (from several threads).
class VoxelForestPredictor {
 public:
  // Validates the forest (std::invalid_argument), which must be of the voxel kind.
  explicit VoxelForestPredictor(const Forest& forest);

  int num_classes() const { return num_classes_; }
  int num_trees() const { return static_cast<int>(roots_.size()); }
  int pad_vox() const { return pad_; }
  bool uses_position() const { return uses_position_; }
  double voxel_size_m() const { return voxel_size_m_; }  // the grid the model was trained on

  // indices: n voxels (ix, iy, iz) inside the grid (std::invalid_argument otherwise);
  // posteriors: n * num_classes floats, written; labels: n bytes, the argmax (first on ties).
  // Either output may be null (not computed), but not both.
  void Predict(const OccupancyView& grid, const int32_t* indices, int64_t n, float* posteriors, uint8_t* labels,
               const PredictOptions& options = {}) const;

  // The posteriors of a subset's classes only: n * subset.num_classes() floats, each the
  // same float as that class's column of the full posteriors. The subset must be this
  // predictor's (std::invalid_argument otherwise).
  void Predict(const OccupancyView& grid, const int32_t* indices, int64_t n, const ClassSubset& subset,
               float* posteriors, const PredictOptions& options = {}) const;

 private:
  friend class ClassSubset;
  void Run(const OccupancyView& grid, const int32_t* indices, int64_t n, const LeafTable& table, float* posteriors,
           uint8_t* labels, const PredictOptions& options) const;

  std::vector<InferenceSplit> splits_;
  std::vector<int32_t> roots_;  // per tree: its root split, or ~row when the tree is one leaf
  std::vector<float> leaf_posteriors_;
  int num_classes_ = 0;
  int pad_ = 0;  // the largest |offset| component over all splits
  bool uses_position_ = false;
  double voxel_size_m_ = 0.0;
};

// Some classes of a predictor's model (ids increasing) for a caller that needs only those,
// such as the parts that feed joints: their leaf rows, narrowed and padded to 64-byte lines,
// cost one cache line a tree and voxel instead of the whole row (27 classes: 108 bytes,
// two or three lines). Made once per predictor; valid while it lives; move-only.
class ClassSubset {
 public:
  ClassSubset(const VoxelForestPredictor& predictor, std::vector<int> classes);
  ClassSubset(ClassSubset&&) = default;
  ClassSubset& operator=(ClassSubset&&) = default;
  ClassSubset(const ClassSubset&) = delete;
  ClassSubset& operator=(const ClassSubset&) = delete;

  const std::vector<int>& classes() const { return classes_; }
  int num_classes() const { return static_cast<int>(classes_.size()); }

 private:
  friend class VoxelForestPredictor;
  const VoxelForestPredictor* owner_;
  std::vector<int> classes_;
  int64_t num_rows_ = 0;          // one a leaf of the model
  int stride_ = 0;                // floats a row: the classes rounded up to a line
  std::vector<float> storage_;
  const float* rows_ = nullptr;  // inside storage_, on a 64-byte boundary
};

// The reference: the definition read straight off the model, voxel by voxel, tree by
// tree. The fast predictor must agree with it exactly.
void PredictVoxelsReference(const Forest& forest, const OccupancyView& grid, const int32_t* indices, int64_t n,
                            float* posteriors, uint8_t* labels);

// Throws std::invalid_argument for a bad grid or an index outside it.
void CheckPredictInputs(const OccupancyView& grid, const int32_t* indices, int64_t n);
// A position reference is a voxel index of the grid or near it; beyond this it is garbage.
constexpr int kMaxPositionReference = 1 << 28;

// Throws std::invalid_argument when a model with position tests gets a grid without a
// reference, or a reference beyond +-kMaxPositionReference.
void CheckPositionReference(bool uses_position, const OccupancyView& grid);

}  // namespace voxmocap::forest
