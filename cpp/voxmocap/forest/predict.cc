#include "voxmocap/forest/predict.h"

#include <omp.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "voxmocap/core/check.h"

namespace voxmocap::forest {

// The leaf rows that inference averages: the model's (every class) or a ClassSubset's
// (some classes, each row padded to a cache line). Row r starts at rows + r * stride.
struct LeafTable {
  const float* rows;
  int64_t num_rows;
  int stride;   // floats from one row to the next
  int columns;  // classes a row, and posteriors written a voxel
};

namespace {

// Names a type as a value, for a generic lambda to be told which grid to use.
template <class T>
struct TypeTag {
  using type = T;
};

// A split compiled for one grid layout: half a cache line. A position test has
// off[4] == kPositionMark (no probe offset is: |offset| < the frame's volume < 2^31) and
// off[0..2] = (axis, lo, shift).
struct alignas(32) CompiledSplit {
  int32_t off[kVoxelFeatureTests];  // each probe's offset in the layout (Grid::Offset)
  uint32_t left_bins;
  int32_t child[2];  // split index, or ~leaf row
};
constexpr int32_t kPositionMark = INT32_MIN;
static_assert(sizeof(CompiledSplit) == 32, "a compiled split is meant to be 32 bytes");

// Per calling thread, reused between calls (Predict may run concurrently from several
// threads; the OpenMP workers of one call only read these).
struct Scratch {
  std::vector<uint8_t> grid;
  std::vector<CompiledSplit> splits;
};
Scratch& ThreadScratch() {
  thread_local Scratch s;
  return s;
}

// The padded frame around the indices' bounding box: voxel (x, y, z) of the caller's grid
// is element (x - ox) * sx + (y - oy) * sy + (z - oz) of the layout. Every probe of every
// index lands inside it. Only the part of the frame inside the grid is copied; the rest is
// zero. sy and sx are multiples of 8 and the copied part of a z row starts on a multiple of
// 8, so that the bit layout packs whole bytes.
struct Frame {
  int64_t ox = 0, oy = 0, oz = 0;
  int64_t dimx = 0, dimy = 0, dimz = 0;  // dimz a multiple of 8
  int64_t sx = 0, sy = 0;
  int cx0 = 0, cx1 = 0, cy0 = 0, cy1 = 0, cz0 = 0, cz1 = 0;  // the copied box, grid coordinates
  int64_t Volume() const { return dimx * sx; }

  Frame(const OccupancyView& g, const int32_t* indices, int64_t n, int pad) {
    int lo[3] = {INT_MAX, INT_MAX, INT_MAX}, hi[3] = {INT_MIN, INT_MIN, INT_MIN};
    for (int64_t i = 0; i < n; ++i) {
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], indices[3 * i + k]);
        hi[k] = std::max(hi[k], indices[3 * i + k]);
      }
    }
    const int size[3] = {g.size_vox.x(), g.size_vox.y(), g.size_vox.z()};
    int c0[3], c1[3];
    for (int k = 0; k < 3; ++k) {
      c0[k] = std::max(0, lo[k] - pad);
      c1[k] = std::min(size[k], hi[k] + pad + 1);
    }
    cx0 = c0[0], cx1 = c1[0], cy0 = c0[1], cy1 = c1[1], cz0 = c0[2], cz1 = c1[2];
    ox = int64_t{lo[0]} - pad;
    oy = int64_t{lo[1]} - pad;
    const int64_t lead = cz0 - (int64_t{lo[2]} - pad);  // >= 0 padding before the copied z
    oz = cz0 - (lead + 7) / 8 * 8;
    dimx = int64_t{hi[0]} - lo[0] + 1 + 2 * pad;
    dimy = int64_t{hi[1]} - lo[1] + 1 + 2 * pad;
    dimz = (int64_t{hi[2]} + pad + 1 - oz + 7) / 8 * 8;
    sy = dimz;
    sx = dimy * sy;
  }
  int64_t Index(int x, int y, int z) const { return (x - ox) * sx + (y - oy) * sy + (z - oz); }
};

// Bit i of the result = (src[i] != 0), for 16 bytes.
inline uint32_t NonZeroMask16(const uint8_t* src) {
#ifdef __SSE2__
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src));
  return ~static_cast<uint32_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_setzero_si128()))) & 0xFFFFu;
#else
  uint32_t m = 0;
  for (int i = 0; i < 16; ++i) m |= static_cast<uint32_t>(src[i] != 0) << i;
  return m;
#endif
}

// The occupancy bit-packed along the frame's linear index: element e is bit e % 8 of byte e / 8.
struct BitGrid {
  const uint8_t* bits;
  int64_t Base(const Frame& f, int x, int y, int z) const { return f.Index(x, y, z); }
  static int32_t Offset(const Frame& f, int dx, int dy, int dz) {
    return static_cast<int32_t>(dx * f.sx + dy * f.sy + dz);
  }
  int Probe(int64_t base, int32_t off) const {
    const int64_t e = base + off;
    return (bits[e >> 3] >> (e & 7)) & 1;
  }
  static void Fill(const OccupancyView& g, const Frame& f, std::vector<uint8_t>& buf, int threads) {
    buf.assign(static_cast<size_t>(f.Volume() / 8 + 1), 0);
    const int ny = g.size_vox.y(), nz = g.size_vox.z();
    const int len = f.cz1 - f.cz0;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = f.cx0; x < f.cx1; ++x) {
      for (int y = f.cy0; y < f.cy1; ++y) {
        const uint8_t* src = g.data + (static_cast<int64_t>(x) * ny + y) * nz + f.cz0;
        uint8_t* dst = buf.data() + f.Index(x, y, f.cz0) / 8;  // byte aligned (Frame)
        int z = 0;
        for (; z + 16 <= len; z += 16) {
          const uint32_t m = NonZeroMask16(src + z);
          dst[z / 8] = static_cast<uint8_t>(m);
          dst[z / 8 + 1] = static_cast<uint8_t>(m >> 8);
        }
        for (; z < len; ++z) dst[z / 8] |= static_cast<uint8_t>((src[z] != 0) << (z & 7));
      }
    }
  }
};

// The occupancy as bytes in the frame: one load a probe, eight times the memory.
struct ByteGrid {
  const uint8_t* bytes;
  int64_t Base(const Frame& f, int x, int y, int z) const { return f.Index(x, y, z); }
  static int32_t Offset(const Frame& f, int dx, int dy, int dz) {
    return static_cast<int32_t>(dx * f.sx + dy * f.sy + dz);
  }
  int Probe(int64_t base, int32_t off) const { return bytes[base + off]; }
  static void Fill(const OccupancyView& g, const Frame& f, std::vector<uint8_t>& buf, int threads) {
    buf.assign(static_cast<size_t>(f.Volume()), 0);
    const int ny = g.size_vox.y(), nz = g.size_vox.z();
    const int len = f.cz1 - f.cz0;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = f.cx0; x < f.cx1; ++x) {
      for (int y = f.cy0; y < f.cy1; ++y) {
        const uint8_t* src = g.data + (static_cast<int64_t>(x) * ny + y) * nz + f.cz0;
        uint8_t* dst = buf.data() + f.Index(x, y, f.cz0);
        for (int z = 0; z < len; ++z) dst[z] = src[z] != 0;
      }
    }
  }
};

// The caller's bytes with a bounds check a probe: base packs (x, y, z) 21 bits each, an
// offset packs (dx, dy, dz) as int8 each.
struct DirectGrid {
  const OccupancyView* g;
  int64_t Base(const Frame&, int x, int y, int z) const {
    return static_cast<int64_t>(x) << 42 | static_cast<int64_t>(y) << 21 | z;
  }
  static int32_t Offset(const Frame&, int dx, int dy, int dz) {
    return static_cast<int32_t>((dx & 0xFF) | (dy & 0xFF) << 8 | (dz & 0xFF) << 16);
  }
  int Probe(int64_t base, int32_t off) const {
    const int x = static_cast<int>(base >> 42), y = static_cast<int>((base >> 21) & 0x1FFFFF),
              z = static_cast<int>(base & 0x1FFFFF);
    return g->Occupied(x + static_cast<int8_t>(off & 0xFF), y + static_cast<int8_t>((off >> 8) & 0xFF),
                       z + static_cast<int8_t>((off >> 16) & 0xFF));
  }
};


// Sends voxels [lo, hi) through every tree and writes their averaged posteriors (the
// table's columns) and, if asked, labels (the argmax; only for a table of every class).
// Node by node, not voxel by voxel: every voxel of the range starts at a tree's root; at
// each split the voxels that reached it are tested with the split's offsets held in
// registers and partitioned into its two children's ranges, which are split in turn (depth
// first, an explicit stack). A voxel-level then costs its five probes and a branchless
// partition write. The voxel-by-voxel descent this replaced (16 interleaved lanes, each
// loading its own node every level) was bound by those per-lane instructions, not by
// memory: on the demo model (3 trees, 209k nodes) and 70k voxels of a person it took 31-35
// ms on one core and 16-20 ms on two, this 21-24 and 12-14 (session 5, same run, this
// Xeon). Each voxel still ends in the same leaf, so the posteriors are the same bits.
// kPosition: the forest has position tests; reference is the grid's position reference.
template <class Grid, bool kPosition>
void RunRange(const Grid& grid, const Frame& frame, const CompiledSplit* splits, const int32_t* roots, int T,
                    const LeafTable& table, const int32_t* indices, int64_t lo, int64_t hi, float* posteriors,
                    uint8_t* labels, const Eigen::Vector3i& reference) {
  const int64_t m = hi - lo;
  if (m <= 0) return;
  // Padded layouts index the frame with int32 (Run sends larger frames to DirectGrid),
  // which halves the bytes each partition pass moves.
  using BaseInt = std::conditional_t<std::is_same_v<Grid, DirectGrid>, int64_t, int32_t>;
  struct Item {
    BaseInt base;
    BaseInt id;  // voxel lo + id
  };
  struct Task {
    int32_t node;
    int32_t in_a;
    int64_t begin, end;
  };
  // Per worker thread, reused between calls: only grown, never cleared (every slot read is
  // written first in the same call).
  static thread_local std::vector<Item> a, b;
  static thread_local std::vector<int32_t> rows;
  static thread_local std::vector<Task> stack;
  if (a.size() < static_cast<size_t>(m)) a.resize(m), b.resize(m);
  if (rows.size() < static_cast<size_t>(m) * T) rows.resize(static_cast<size_t>(m) * T);
  for (int t = 0; t < T; ++t) {
    for (int64_t i = 0; i < m; ++i) {
      const int32_t* v = indices + 3 * (lo + i);
      a[i] = {static_cast<BaseInt>(grid.Base(frame, v[0], v[1], v[2])), static_cast<BaseInt>(i)};
    }
    stack.push_back({roots[t], 1, 0, m});
    while (!stack.empty()) {
      const Task k = stack.back();
      stack.pop_back();
      const Item* src = k.in_a ? a.data() : b.data();
      Item* dst = k.in_a ? b.data() : a.data();
      if (k.node < 0) {
        for (int64_t i = k.begin; i < k.end; ++i) rows[static_cast<int64_t>(src[i].id) * T + t] = ~k.node;
        continue;
      }
      const CompiledSplit& nd = splits[k.node];
      const uint32_t left_bins = nd.left_bins;
      int64_t l = k.begin, r = k.end - 1;
      // The range's items into dst, those whose code is in the left set first. Both ends are
      // written and one advanced: no branch on the test's outcome.
      auto partition = [&](auto code_of) {
        for (int64_t i = k.begin; i < k.end; ++i) {
          const Item it = src[i];
          const int64_t left = (left_bins >> code_of(it)) & 1u;
          dst[l] = it;
          dst[r] = it;
          l += left;
          r -= 1 - left;
        }
      };
      if (kPosition && nd.off[4] == kPositionMark) {
        const int axis = nd.off[0], bin_lo = nd.off[1], shift = nd.off[2];
        partition([&](const Item& it) {
          return PositionBin(indices[3 * (lo + it.id) + axis] - reference[axis], bin_lo, shift);
        });
      } else {
        const int32_t o0 = nd.off[0], o1 = nd.off[1], o2 = nd.off[2], o3 = nd.off[3], o4 = nd.off[4];
        partition([&](const Item& it) {
          const int64_t p = it.base;
          return grid.Probe(p, o0) | grid.Probe(p, o1) << 1 | grid.Probe(p, o2) << 2 | grid.Probe(p, o3) << 3 |
                 grid.Probe(p, o4) << 4;
        });
      }
      const int32_t flip = k.in_a ^ 1;
      if (l < k.end) stack.push_back({nd.child[1], flip, l, k.end});
      if (k.begin < l) stack.push_back({nd.child[0], flip, k.begin, l});
    }
  }
  const int C = table.columns;
  std::vector<float> scratch(static_cast<size_t>(C));
  const float num_trees = static_cast<float>(T);
  // The same operations in the same order as the reference: 0 + tree 0 + tree 1 + ...,
  // then divided by the number of trees.
  for (int64_t i = 0; i < m; ++i) {
    const int32_t* rr = rows.data() + i * T;
    float* out = posteriors ? posteriors + (lo + i) * C : scratch.data();
    const float* row0 = table.rows + static_cast<int64_t>(rr[0]) * table.stride;
    for (int c = 0; c < C; ++c) out[c] = 0.0f + row0[c];
    for (int t = 1; t < T; ++t) {
      const float* row = table.rows + static_cast<int64_t>(rr[t]) * table.stride;
      for (int c = 0; c < C; ++c) out[c] += row[c];
    }
    for (int c = 0; c < C; ++c) out[c] = out[c] / num_trees;
    if (labels) {
      int best = 0;
      for (int c = 1; c < C; ++c) best = out[c] > out[best] ? c : best;
      labels[lo + i] = static_cast<uint8_t>(best);
    }
  }
}

}  // namespace

VoxelForestPredictor::VoxelForestPredictor(const Forest& forest) {
  forest.Validate();
  VOXMOCAP_CHECK(forest.feature_kind == FeatureKind::kVoxelOccupancy5, "predict: not a voxel-feature forest");
  num_classes_ = forest.num_classes;
  voxel_size_m_ = forest.voxel_size_m;
  int32_t leaf_base = 0;
  for (const Tree& tree : forest.trees) {
    // Slots depth-first, left first: a split's left child, when a split, is the next slot.
    std::vector<int32_t> slot(tree.nodes.size(), -1);
    std::vector<int32_t> order;
    if (tree.nodes[0].leaf < 0) {
      std::vector<int32_t> stack{0};
      const int32_t first = static_cast<int32_t>(splits_.size());
      while (!stack.empty()) {
        const int32_t node = stack.back();
        stack.pop_back();
        slot[node] = first + static_cast<int32_t>(order.size());
        order.push_back(node);
        const int32_t left = tree.nodes[node].left;
        if (tree.nodes[left + 1].leaf < 0) stack.push_back(left + 1);
        if (tree.nodes[left].leaf < 0) stack.push_back(left);
      }
    }
    auto ref = [&](int32_t node) { return tree.nodes[node].leaf >= 0 ? ~(leaf_base + tree.nodes[node].leaf) : slot[node]; };
    roots_.push_back(ref(0));
    for (const int32_t node : order) {
      const Node& nd = tree.nodes[node];
      Split s{};
      s.left_bins = nd.left_bins;
      const float* params = &tree.params[static_cast<size_t>(node) * kVoxelParamsPerNode];
      if (nd.test == kPositionTest) {
        s.position = uses_position_ = true;
        for (int k = 0; k < 3; ++k) s.pos[k] = static_cast<int16_t>(params[k]);  // ranges checked by Validate
      } else {
        for (int k = 0; k < kVoxelParamsPerNode; ++k) {
          const int d = static_cast<int>(params[k]);
          s.d[k] = static_cast<int8_t>(d);  // |d| <= kMaxWindowVox / 2 = 127, checked by Validate
          pad_ = std::max(pad_, std::abs(d));
        }
      }
      s.child[0] = ref(nd.left);
      s.child[1] = ref(nd.left + 1);
      splits_.push_back(s);
    }
    leaf_posteriors_.insert(leaf_posteriors_.end(), tree.leaf_posteriors.begin(), tree.leaf_posteriors.end());
    leaf_base += static_cast<int32_t>(tree.NumLeaves(num_classes_));
  }
  // One split at least, so that the compiled table is never empty.
  if (splits_.empty()) splits_.push_back(Split{{}, false, {}, ~0u, {-1, -1}});
}

namespace {

template <class Grid>
void Dispatch(const Grid& grid, const Frame& frame, const std::vector<CompiledSplit>& splits,
              const std::vector<int32_t>& roots, const LeafTable& table, const int32_t* indices, int64_t n,
              float* posteriors, uint8_t* labels, int threads, bool position, const Eigen::Vector3i& reference) {
  const int T = static_cast<int>(roots.size());
  // Equal shares in voxel order: neighbouring voxels stay on one core.
  threads = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(threads, n / 4096)));
#pragma omp parallel num_threads(threads)
  {
    const int k = omp_get_thread_num(), m = omp_get_num_threads();
    const int64_t lo = n * k / m, hi = n * (k + 1) / m;
    if (position) {
      RunRange<Grid, true>(grid, frame, splits.data(), roots.data(), T, table, indices, lo, hi, posteriors, labels,
                           reference);
    } else {
      RunRange<Grid, false>(grid, frame, splits.data(), roots.data(), T, table, indices, lo, hi, posteriors, labels,
                            reference);
    }
  }
}

}  // namespace

void VoxelForestPredictor::Predict(const OccupancyView& grid, const int32_t* indices, int64_t n, float* posteriors,
                                   uint8_t* labels, const PredictOptions& options) const {
  const int64_t num_rows = static_cast<int64_t>(leaf_posteriors_.size()) / num_classes_;
  Run(grid, indices, n, {leaf_posteriors_.data(), num_rows, num_classes_, num_classes_}, posteriors, labels, options);
}

void VoxelForestPredictor::Predict(const OccupancyView& grid, const int32_t* indices, int64_t n,
                                   const ClassSubset& subset, float* posteriors, const PredictOptions& options) const {
  VOXMOCAP_CHECK(subset.owner_ == this, "predict: the class subset was made for another predictor");
  VOXMOCAP_CHECK(posteriors != nullptr || n == 0, "predict: no output buffer");
  Run(grid, indices, n, {subset.rows_, subset.num_rows_, subset.stride_, subset.num_classes()}, posteriors, nullptr,
      options);
}

void VoxelForestPredictor::Run(const OccupancyView& grid, const int32_t* indices, int64_t n, const LeafTable& table,
                               float* posteriors, uint8_t* labels, const PredictOptions& options) const {
  CheckPredictInputs(grid, indices, n);
  CheckPositionReference(uses_position_, grid);
  VOXMOCAP_CHECK(options.num_threads >= 0, "predict: num_threads must be >= 0");
  if (n == 0) return;
  VOXMOCAP_CHECK(posteriors != nullptr || labels != nullptr, "predict: no output buffers");
  const int threads = options.num_threads > 0 ? options.num_threads : std::max(1, omp_get_max_threads());
  GridLayout layout = options.layout;
  VOXMOCAP_CHECK(layout == GridLayout::kBitPacked || layout == GridLayout::kPaddedBytes ||
                     layout == GridLayout::kDirect,
                 "predict: unknown grid layout " << static_cast<int>(layout));
  const Frame frame(grid, indices, n, pad_);
  // Linear offsets are int32: a frame too large for them (never a person) probes in place.
  if (frame.Volume() >= (int64_t{1} << 31)) layout = GridLayout::kDirect;
  Scratch& scratch = ThreadScratch();
  auto compile = [&](auto offset) {
    scratch.splits.resize(splits_.size());
    // ~2 ms for a 336k-split model: shared between the cores too.
#pragma omp parallel for num_threads(threads) schedule(static)
    for (size_t i = 0; i < splits_.size(); ++i) {
      const Split& s = splits_[i];
      CompiledSplit& c = scratch.splits[i];
      if (s.position) {
        c.off[0] = s.pos[0], c.off[1] = s.pos[1], c.off[2] = s.pos[2], c.off[3] = 0, c.off[4] = kPositionMark;
      } else {
        for (int k = 0; k < kVoxelFeatureTests; ++k) c.off[k] = offset(frame, s.d[3 * k], s.d[3 * k + 1], s.d[3 * k + 2]);
      }
      c.left_bins = s.left_bins;
      c.child[0] = s.child[0];
      c.child[1] = s.child[1];
    }
  };
  // The padded layouts differ only in their grid type: fill the copy, then descend.
  auto padded = [&](auto tag) {
    using Grid = typename decltype(tag)::type;
    compile(Grid::Offset);
    Grid::Fill(grid, frame, scratch.grid, threads);
    Dispatch(Grid{scratch.grid.data()}, frame, scratch.splits, roots_, table, indices, n, posteriors, labels, threads,
             uses_position_, grid.reference_vox);
  };
  switch (layout) {
    case GridLayout::kBitPacked:
      padded(TypeTag<BitGrid>{});
      return;
    case GridLayout::kPaddedBytes:
      padded(TypeTag<ByteGrid>{});
      return;
    case GridLayout::kDirect:
      compile(DirectGrid::Offset);
      Dispatch(DirectGrid{&grid}, frame, scratch.splits, roots_, table, indices, n, posteriors, labels, threads,
               uses_position_, grid.reference_vox);
      return;
  }
}

ClassSubset::ClassSubset(const VoxelForestPredictor& predictor, std::vector<int> classes)
    : owner_(&predictor), classes_(std::move(classes)) {
  const int C = predictor.num_classes();
  VOXMOCAP_CHECK(!classes_.empty(), "class subset: no classes");
  for (size_t k = 0; k < classes_.size(); ++k) {
    VOXMOCAP_CHECK(classes_[k] >= 0 && classes_[k] < C && (k == 0 || classes_[k] > classes_[k - 1]),
                   "class subset: classes must be increasing ids below " << C);
  }
  constexpr int kLineFloats = 64 / sizeof(float);
  stride_ = (num_classes() + kLineFloats - 1) / kLineFloats * kLineFloats;
  const std::vector<float>& full = predictor.leaf_posteriors_;
  num_rows_ = static_cast<int64_t>(full.size()) / C;
  // One spare line so that the rows can start on a line boundary.
  storage_.assign(num_rows_ * stride_ + kLineFloats, 0.0f);
  const uintptr_t address = reinterpret_cast<uintptr_t>(storage_.data());
  float* rows = storage_.data() + (64 - address % 64) % 64 / sizeof(float);
  for (int64_t r = 0; r < num_rows_; ++r) {
    for (int k = 0; k < num_classes(); ++k) rows[r * stride_ + k] = full[r * C + classes_[k]];
  }
  rows_ = rows;
}

}  // namespace voxmocap::forest
