#include "voxmocap/forest/predict.h"

#include <omp.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>

#ifdef __SSE2__
#include <emmintrin.h>
#endif

// The vector kernels are compiled on x86-64 GCC/Clang (function target attributes, so the
// rest of the library needs neither AVX2 nor AVX-512) and used only where the CPU has them.
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define VOXMOCAP_HAVE_AVX512_KERNEL 1
#include <immintrin.h>
#else
#define VOXMOCAP_HAVE_AVX512_KERNEL 0
#endif

#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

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

// Per calling thread, reused between calls (Predict may run concurrently from several
// threads; the OpenMP workers of one call only read these).
struct Scratch {
  std::vector<uint8_t> grid;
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

// Past the end of a padded copy: a vector kernel's gather reads 4 bytes from a probe's first.
constexpr int64_t kSpareBytes = 64;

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
    buf.assign(static_cast<size_t>(f.Volume() / 8 + kSpareBytes), 0);
    const int len = f.cz1 - f.cz0;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = f.cx0; x < f.cx1; ++x) {
      for (int y = f.cy0; y < f.cy1; ++y) {
        const uint8_t* column = g.Column(x, y);
        if (column == nullptr) continue;  // left empty
        const uint8_t* src = column + f.cz0;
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
    buf.assign(static_cast<size_t>(f.Volume() + kSpareBytes), 0);
    const int len = f.cz1 - f.cz0;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = f.cx0; x < f.cx1; ++x) {
      for (int y = f.cy0; y < f.cy1; ++y) {
        const uint8_t* column = g.Column(x, y);
        if (column == nullptr) continue;  // left empty
        const uint8_t* src = column + f.cz0;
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


// The descent, node by node rather than voxel by voxel: all voxels of a core's range start
// at a tree's root; at each split the voxels that reached it are tested with the split's
// offsets held in registers and partitioned into its two children's ranges, which are
// split in turn (depth first, an explicit stack). A voxel-level then costs its five probes
// and a partition write, where a voxel-by-voxel descent (each lane loading its own node
// every level) is bound by those per-lane loads. Each voxel still ends in the same leaf,
// so the posteriors are the same bits. The voxels are two arrays (structure of arrays): where each one's
// probes start in the layout (base) and which voxel of the range it is (id).
template <class BaseInt>
struct WalkBuffers {
  std::vector<BaseInt> base[2];
  std::vector<int32_t> id[2];
  std::vector<int32_t> rows;  // voxel i's leaf row of tree t at i * T + t
  struct Task {
    int32_t node;
    int32_t from;  // which of the two buffer pairs holds the range
    int64_t begin, end;
  };
  std::vector<Task> stack;
};

// Per worker thread, reused between calls: only grown, never cleared (every slot read is
// written first in the same call). The vector kernel's loads and stores past a range's end
// are masked, so no slack is needed.
template <class BaseInt>
WalkBuffers<BaseInt>& ThreadWalkBuffers(int64_t m, int T) {
  static thread_local WalkBuffers<BaseInt> w;
  if (w.id[0].size() < static_cast<size_t>(m)) {
    for (int k = 0; k < 2; ++k) w.base[k].resize(m), w.id[k].resize(m);
  }
  if (w.rows.size() < static_cast<size_t>(m) * T) w.rows.resize(static_cast<size_t>(m) * T);
  return w;
}

// A node that this few voxels reach sends them down to their leaves voxel by voxel (Descent),
// not node by node: below the top levels most nodes hold one or two voxels (a few thousand
// sampled voxels spread over tens of thousands of leaves), and a node's task, its offsets and
// a partition pass cost more than the voxels' own probes. The same leaves, so the same bits.
constexpr int64_t kDescendAtMost = 8;

// The voxels of a small node from `node` down to their leaves, the splits tested as the
// partitions test them, each voxel's leaf row written to rows[id * T + t]. The voxels step
// down together, one level each a turn: each one's next split is a load that depends on its
// last test, and stepping several at once lets those loads overlap. Grid: the layout's probes
// (BitGrid, ByteGrid or DirectGrid).
template <class Grid, class BaseInt>
struct Descent {
  Grid grid;
  const Frame* frame;
  const InferenceSplit* splits;
  const int32_t* indices;  // the range's (position tests)
  Eigen::Vector3i reference;

  void operator()(int32_t node, const BaseInt* base, const int32_t* id, int64_t count, int32_t* rows, int T,
                  int t) const {
    int32_t at[kDescendAtMost];
    for (int64_t k = 0; k < count; ++k) at[k] = node;
    for (bool more = true; more;) {
      more = false;
      for (int64_t k = 0; k < count; ++k) {
        if (at[k] < 0) continue;
        const InferenceSplit& nd = splits[at[k]];
        int code = 0;
        if (nd.position) {
          const int axis = nd.pos[0];
          code = PositionBin(indices[3 * id[k] + axis], nd.pos[1] + reference[axis], nd.pos[2]);
        } else {
          for (int q = 0; q < kVoxelFeatureTests; ++q) {
            code |= grid.Probe(base[k], Grid::Offset(*frame, nd.d[3 * q], nd.d[3 * q + 1], nd.d[3 * q + 2])) << q;
          }
        }
        at[k] = nd.child[((nd.left_bins >> code) & 1u) ^ 1u];
        more |= at[k] >= 0;
      }
    }
    for (int64_t k = 0; k < count; ++k) rows[static_cast<int64_t>(id[k]) * T + t] = ~at[k];
  }
};

// Walks voxels [0, m) of a range through every tree and writes each one's leaf rows into
// w.rows. base_of(i): voxel i's base. partition(split, src base, src id, begin, end, dst
// base, dst id): writes the range's voxels into dst, those that go left first, and returns
// where the right ones start. descend: Descent's call, for the nodes that kDescendAtMost
// voxels or fewer reach.
template <class BaseInt, class BaseOf, class Partition, class Descend>
void WalkTrees(const InferenceSplit* splits, const int32_t* roots, int T, int64_t m, WalkBuffers<BaseInt>& w,
               BaseOf base_of, Partition partition, Descend descend) {
  for (int t = 0; t < T; ++t) {
    for (int64_t i = 0; i < m; ++i) {
      w.base[0][i] = static_cast<BaseInt>(base_of(i));
      w.id[0][i] = static_cast<int32_t>(i);
    }
    w.stack.push_back({roots[t], 0, 0, m});
    while (!w.stack.empty()) {
      const auto k = w.stack.back();
      w.stack.pop_back();
      const BaseInt* sb = w.base[k.from].data();
      const int32_t* si = w.id[k.from].data();
      if (k.node < 0) {
        for (int64_t i = k.begin; i < k.end; ++i) w.rows[static_cast<int64_t>(si[i]) * T + t] = ~k.node;
        continue;
      }
      if (k.end - k.begin <= kDescendAtMost) {
        descend(k.node, sb + k.begin, si + k.begin, k.end - k.begin, w.rows.data(), T, t);
        continue;
      }
      const InferenceSplit& nd = splits[k.node];
      const int to = k.from ^ 1;
      const int64_t l = partition(nd, sb, si, k.begin, k.end, w.base[to].data(), w.id[to].data());
      if (l < k.end) w.stack.push_back({nd.child[1], to, l, k.end});
      if (k.begin < l) w.stack.push_back({nd.child[0], to, k.begin, l});
    }
  }
}

// How many voxels ahead the averaging prefetches leaf rows (see AverageLeafRows).
constexpr int64_t kLeafRowsAhead = 16;

// Asks for the first and last line of a voxel's T leaf rows.
inline void PrefetchLeafRows(const LeafTable& table, const int32_t* rows, int T) {
  for (int t = 0; t < T; ++t) {
    const char* p = reinterpret_cast<const char*>(table.rows + static_cast<int64_t>(rows[t]) * table.stride);
    __builtin_prefetch(p);
    __builtin_prefetch(p + table.columns * sizeof(float) - 1);
  }
}

// Writes the averaged posteriors (the table's columns) of voxels lo + [0, m) from their
// leaf rows and, if asked, labels (the argmax; only for a table of every class). The same
// operations in the same order as the reference: 0 + tree 0 + tree 1 + ..., then divided by
// the number of trees. The rows are scattered over the table (megabytes), so the next
// voxels' rows are prefetched, far enough ahead to cover a miss to memory.
void AverageLeafRows(const int32_t* rows, int T, const LeafTable& table, int64_t lo, int64_t m, float* posteriors,
                     uint8_t* labels) {
  const int C = table.columns;
  std::vector<float> scratch(static_cast<size_t>(C));
  const float num_trees = static_cast<float>(T);
  for (int64_t i = 0; i < m; ++i) {
    const int32_t* rr = rows + i * T;
    if (i + kLeafRowsAhead < m) PrefetchLeafRows(table, rr + kLeafRowsAhead * T, T);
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

// What every kernel of a call shares.
struct RangeJob {
  const Frame* frame;
  const InferenceSplit* splits;
  const int32_t* roots;
  int T;
  LeafTable table;
  const int32_t* indices;
  float* posteriors;
  uint8_t* labels;
  Eigen::Vector3i reference;  // the grid's position reference (position tests)
};

// The vector kernels' descent below small nodes, on their padded layout.
template <bool kBits>
auto DescentOf(const uint8_t* layout, const Frame& frame, const RangeJob& job, const int32_t* indices) {
  using Grid = std::conditional_t<kBits, BitGrid, ByteGrid>;
  return Descent<Grid, int32_t>{Grid{layout}, &frame, job.splits, indices, job.reference};
}

// The scalar kernel, any layout: a branchless partition (both ends written, one advanced).
// kPosition: the forest has position tests.
template <class Grid, bool kPosition>
void RunRangeScalar(const Grid& grid, const RangeJob& job, int64_t lo, int64_t hi) {
  const int64_t m = hi - lo;
  if (m <= 0) return;
  // Padded layouts index the frame with int32 (Run sends larger frames to DirectGrid),
  // which halves the bytes each partition pass moves.
  using BaseInt = std::conditional_t<std::is_same_v<Grid, DirectGrid>, int64_t, int32_t>;
  WalkBuffers<BaseInt>& w = ThreadWalkBuffers<BaseInt>(m, job.T);
  const Frame& frame = *job.frame;
  const int32_t* indices = job.indices + 3 * lo;
  auto base_of = [&](int64_t i) {
    const int32_t* v = indices + 3 * i;
    return grid.Base(frame, v[0], v[1], v[2]);
  };
  auto partition = [&](const InferenceSplit& nd, const BaseInt* sb, const int32_t* si, int64_t begin, int64_t end,
                       BaseInt* db, int32_t* di) {
    const uint32_t left_bins = nd.left_bins;
    int64_t l = begin, r = end - 1;
    auto split_by = [&](auto code_of) {
      for (int64_t i = begin; i < end; ++i) {
        const BaseInt b = sb[i];
        const int32_t id = si[i];
        const int64_t left = (left_bins >> code_of(b, id)) & 1u;
        db[l] = b, di[l] = id;
        db[r] = b, di[r] = id;
        l += left;
        r -= 1 - left;
      }
    };
    if (kPosition && nd.position) {
      const int axis = nd.pos[0], bin_lo = nd.pos[1] + job.reference[axis], shift = nd.pos[2];
      split_by([&](BaseInt, int32_t id) { return PositionBin(indices[3 * id + axis], bin_lo, shift); });
    } else {
      int32_t o[kVoxelFeatureTests];
      for (int q = 0; q < kVoxelFeatureTests; ++q) o[q] = Grid::Offset(frame, nd.d[3 * q], nd.d[3 * q + 1], nd.d[3 * q + 2]);
      const int32_t o0 = o[0], o1 = o[1], o2 = o[2], o3 = o[3], o4 = o[4];
      split_by([&](BaseInt p, int32_t) {
        return grid.Probe(p, o0) | grid.Probe(p, o1) << 1 | grid.Probe(p, o2) << 2 | grid.Probe(p, o3) << 3 |
               grid.Probe(p, o4) << 4;
      });
    }
    return l;
  };
  WalkTrees<BaseInt>(job.splits, job.roots, job.T, m, w, base_of, partition,
                     Descent<Grid, BaseInt>{grid, &frame, job.splits, indices, job.reference});
  AverageLeafRows(w.rows.data(), job.T, job.table, lo, m, job.posteriors, job.labels);
}

#if VOXMOCAP_HAVE_AVX512_KERNEL
// The vector kernel, padded layouts only (kBits: BitGrid, else ByteGrid): 16 voxels a step,
// their five probes gathered, the partition done by compressing the left and right lanes.
// The gathers read 4 bytes from each probe's byte: the layouts keep 64 spare bytes at the
// end, and the right lanes keep their order (not reversed as in the scalar kernel), which
// changes only the order of voxels within a node, never a leaf. The bit-packed copy is the
// faster layout here (tools/bench_forest.py compares them): it is an eighth of the bytes,
// so it stays in L2, and the vector shifts and masks that a bit probe costs are cheap.
// GCC 12's unmasked AVX-512 intrinsics start from _mm512_undefined_epi32(), a
// self-initialised variable that -Wmaybe-uninitialized reports once inlined: a false alarm.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

// GCC does not carry a function's target attribute into the lambdas inside it, so the
// vector partition is a functor whose call operator has it.
template <bool kBits>
struct Avx512Partition {
  const uint8_t* layout;
  const Frame* frame;
  const int32_t* indices;  // the range's
  Eigen::Vector3i reference;

  __attribute__((target("avx512f,popcnt"))) int64_t operator()(const InferenceSplit& nd, const int32_t* sb,
                                                               const int32_t* si, int64_t begin, int64_t end,
                                                               int32_t* db, int32_t* di) const {
    const __m512i zero = _mm512_setzero_si512(), one = _mm512_set1_epi32(1);
    const __m512i left_bins = _mm512_set1_epi32(static_cast<int32_t>(nd.left_bins));
    __m512i off[kVoxelFeatureTests];
    for (int q = 0; q < kVoxelFeatureTests; ++q) {
      off[q] = _mm512_set1_epi32(ByteGrid::Offset(*frame, nd.d[3 * q], nd.d[3 * q + 1], nd.d[3 * q + 2]));
    }
    const int axis = nd.pos[0];
    const __m512i pos_lo = _mm512_set1_epi32(nd.position ? nd.pos[1] + reference[axis] : 0);
    const __m512i pos_shift = _mm512_set1_epi32(nd.pos[2]);
    const __m512i pos_column = _mm512_set1_epi32(axis);
    const __m512i max_bin = _mm512_set1_epi32(kPositionNumBins - 1);
    int64_t l = begin, r = end;
    for (int64_t i = begin; i < end; i += 16) {
      const int64_t count = end - i;
      const __mmask16 lane = count >= 16 ? 0xFFFF : static_cast<__mmask16>((1u << count) - 1);
      const __m512i vb = _mm512_maskz_loadu_epi32(lane, sb + i);
      const __m512i vi = _mm512_maskz_loadu_epi32(lane, si + i);
      __m512i code = zero;
      if (nd.position) {
        // indices[3 * id + axis]: 3 * id < 3 * m, which Run keeps inside int32.
        const __m512i at = _mm512_add_epi32(_mm512_add_epi32(_mm512_add_epi32(vi, vi), vi), pos_column);
        const __m512i c = _mm512_mask_i32gather_epi32(zero, lane, at, indices, 4);
        code = _mm512_srav_epi32(_mm512_sub_epi32(c, pos_lo), pos_shift);
        code = _mm512_min_epi32(_mm512_max_epi32(code, zero), max_bin);
      } else {
        for (int q = 0; q < kVoxelFeatureTests; ++q) {
          const __m512i e = _mm512_add_epi32(vb, off[q]);
          __mmask16 hit;
          if (kBits) {
            const __m512i g = _mm512_mask_i32gather_epi32(zero, lane, _mm512_srai_epi32(e, 3), layout, 1);
            hit = _mm512_test_epi32_mask(_mm512_srlv_epi32(g, _mm512_and_si512(e, _mm512_set1_epi32(7))), one);
          } else {
            const __m512i g = _mm512_mask_i32gather_epi32(zero, lane, e, layout, 1);
            hit = _mm512_test_epi32_mask(g, _mm512_set1_epi32(0xFF));
          }
          code = _mm512_mask_or_epi32(code, hit, code, _mm512_set1_epi32(1 << q));
        }
      }
      const __mmask16 goes_left = _mm512_mask_test_epi32_mask(lane, _mm512_srlv_epi32(left_bins, code), one);
      const __mmask16 goes_right = lane & ~goes_left;
      const int nl = __builtin_popcount(goes_left), nr = __builtin_popcount(goes_right);
      const __mmask16 first_l = static_cast<__mmask16>((1u << nl) - 1), first_r = static_cast<__mmask16>((1u << nr) - 1);
      _mm512_mask_storeu_epi32(db + l, first_l, _mm512_maskz_compress_epi32(goes_left, vb));
      _mm512_mask_storeu_epi32(di + l, first_l, _mm512_maskz_compress_epi32(goes_left, vi));
      r -= nr;
      _mm512_mask_storeu_epi32(db + r, first_r, _mm512_maskz_compress_epi32(goes_right, vb));
      _mm512_mask_storeu_epi32(di + r, first_r, _mm512_maskz_compress_epi32(goes_right, vi));
      l += nl;
    }
    return l;
  }
};

// AverageLeafRows, 16 classes a step: the same IEEE additions and division per class, so
// the same bits.
__attribute__((target("avx512f"))) void AverageLeafRowsAvx512(const int32_t* rows, int T, const LeafTable& table,
                                                              int64_t lo, int64_t m, float* posteriors,
                                                              uint8_t* labels) {
  const int C = table.columns;
  std::vector<float> scratch(static_cast<size_t>(C));
  const __m512 zero = _mm512_setzero_ps(), num_trees = _mm512_set1_ps(static_cast<float>(T));
  constexpr int kMaxChunks = 256 / 16;  // Forest::Validate: at most 256 classes
  const int chunks = (C + 15) / 16;
  __mmask16 lanes[kMaxChunks];
  for (int k = 0; k < chunks; ++k) {
    lanes[k] = C - 16 * k >= 16 ? 0xFFFF : static_cast<__mmask16>((1u << (C - 16 * k)) - 1);
  }
  for (int64_t i = 0; i < m; ++i) {
    const int32_t* rr = rows + i * T;
    if (i + kLeafRowsAhead < m) PrefetchLeafRows(table, rr + kLeafRowsAhead * T, T);
    float* out = posteriors ? posteriors + (lo + i) * C : scratch.data();
    // The averages stay in registers for the label: reading them back from the masked
    // stores would wait for them (a masked store does not forward to a load).
    __m512 average[kMaxChunks];
    for (int k = 0; k < chunks; ++k) {
      const int c = 16 * k;
      __m512 sum = zero;
      for (int t = 0; t < T; ++t) {
        sum = _mm512_add_ps(sum, _mm512_maskz_loadu_ps(lanes[k], table.rows + static_cast<int64_t>(rr[t]) * table.stride + c));
      }
      average[k] = _mm512_div_ps(sum, num_trees);
      _mm512_mask_storeu_ps(out + c, lanes[k], average[k]);
    }
    if (labels) {
      // The first class holding the largest posterior, as the scalar loop's strict ">"
      // picks (the rows are finite: Forest::Validate).
      __m512 top = _mm512_set1_ps(-1.0f);
      for (int k = 0; k < chunks; ++k) top = _mm512_mask_max_ps(top, lanes[k], top, average[k]);
      const __m512 best_value = _mm512_set1_ps(_mm512_reduce_max_ps(top));
      int best = 0;
      for (int k = 0; k < chunks; ++k) {
        const __mmask16 hit = _mm512_mask_cmp_ps_mask(lanes[k], average[k], best_value, _CMP_EQ_OQ);
        if (hit) {
          best = 16 * k + __builtin_ctz(hit);
          break;
        }
      }
      labels[lo + i] = static_cast<uint8_t>(best);
    }
  }
}

// The AVX2 kernel: the AVX-512 one's walk, 8 voxels a step. AVX2 has gathers but no
// compress, so the lanes that go one way are packed by a permutation looked up by their
// 8-bit mask. Its partition keeps the right lanes in order, as the AVX-512 one does.
struct Avx2Tables {
  alignas(32) int32_t pack[256][8];   // lane indices of the mask's set bits, first
  alignas(32) int32_t first[9][8];    // -1 in the first n lanes: a store mask of n lanes
  Avx2Tables() {
    for (int mask = 0; mask < 256; ++mask) {
      int k = 0;
      for (int lane = 0; lane < 8; ++lane) {
        if (mask & (1 << lane)) pack[mask][k++] = lane;
      }
      for (; k < 8; ++k) pack[mask][k] = 0;
    }
    for (int n = 0; n <= 8; ++n) {
      for (int lane = 0; lane < 8; ++lane) first[n][lane] = lane < n ? -1 : 0;
    }
  }
};
const Avx2Tables& TheAvx2Tables() {
  static const Avx2Tables tables;
  return tables;
}

template <bool kBits>
struct Avx2Partition {
  const uint8_t* layout;
  const Frame* frame;
  const int32_t* indices;  // the range's
  Eigen::Vector3i reference;
  const Avx2Tables* tables;

  __attribute__((target("avx2,popcnt"))) int64_t operator()(const InferenceSplit& nd, const int32_t* sb,
                                                             const int32_t* si, int64_t begin, int64_t end,
                                                             int32_t* db, int32_t* di) const {
    const __m256i zero = _mm256_setzero_si256(), one = _mm256_set1_epi32(1);
    const __m256i left_bins = _mm256_set1_epi32(static_cast<int32_t>(nd.left_bins));
    __m256i off[kVoxelFeatureTests];
    for (int q = 0; q < kVoxelFeatureTests; ++q) {
      off[q] = _mm256_set1_epi32(ByteGrid::Offset(*frame, nd.d[3 * q], nd.d[3 * q + 1], nd.d[3 * q + 2]));
    }
    const int axis = nd.pos[0];
    const __m256i pos_lo = _mm256_set1_epi32(nd.position ? nd.pos[1] + reference[axis] : 0);
    const __m256i pos_shift = _mm256_set1_epi32(nd.pos[2]);
    const __m256i pos_column = _mm256_set1_epi32(axis);
    const __m256i max_bin = _mm256_set1_epi32(kPositionNumBins - 1);
    const __m256i seven = _mm256_set1_epi32(7), low_byte = _mm256_set1_epi32(0xFF);
    const int* layout_words = reinterpret_cast<const int*>(layout);
    const int* index_words = reinterpret_cast<const int*>(indices);
    int64_t l = begin, r = end;
    for (int64_t i = begin; i < end; i += 8) {
      const int64_t count = end - i;
      const int n = count >= 8 ? 8 : static_cast<int>(count);
      const __m256i lane = _mm256_load_si256(reinterpret_cast<const __m256i*>(tables->first[n]));
      const __m256i vb = _mm256_maskload_epi32(sb + i, lane);
      const __m256i vi = _mm256_maskload_epi32(si + i, lane);
      __m256i code = zero;
      if (nd.position) {
        const __m256i at = _mm256_add_epi32(_mm256_add_epi32(_mm256_add_epi32(vi, vi), vi), pos_column);
        const __m256i c = _mm256_mask_i32gather_epi32(zero, index_words, at, lane, 4);
        code = _mm256_srav_epi32(_mm256_sub_epi32(c, pos_lo), pos_shift);
        code = _mm256_min_epi32(_mm256_max_epi32(code, zero), max_bin);
      } else {
        for (int q = 0; q < kVoxelFeatureTests; ++q) {
          const __m256i e = _mm256_add_epi32(vb, off[q]);
          __m256i bit;
          if (kBits) {
            // (the gathers read 4 bytes from a byte address: the layouts keep spare bytes)
            const __m256i g = _mm256_mask_i32gather_epi32(zero, layout_words, _mm256_srai_epi32(e, 3), lane, 1);
            bit = _mm256_and_si256(_mm256_srlv_epi32(g, _mm256_and_si256(e, seven)), one);
          } else {
            const __m256i g = _mm256_mask_i32gather_epi32(zero, layout_words, e, lane, 1);
            bit = _mm256_min_epu32(_mm256_and_si256(g, low_byte), one);
          }
          code = _mm256_or_si256(code, _mm256_slli_epi32(bit, q));
        }
      }
      const __m256i left = _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_srlv_epi32(left_bins, code), one), one);
      const int lanes = (1 << n) - 1;
      const int goes_left = _mm256_movemask_ps(_mm256_castsi256_ps(left)) & lanes;
      const int goes_right = lanes & ~goes_left;
      const int nl = __builtin_popcount(goes_left), nr = __builtin_popcount(goes_right);
      const __m256i pl = _mm256_load_si256(reinterpret_cast<const __m256i*>(tables->pack[goes_left]));
      const __m256i pr = _mm256_load_si256(reinterpret_cast<const __m256i*>(tables->pack[goes_right]));
      const __m256i ml = _mm256_load_si256(reinterpret_cast<const __m256i*>(tables->first[nl]));
      const __m256i mr = _mm256_load_si256(reinterpret_cast<const __m256i*>(tables->first[nr]));
      _mm256_maskstore_epi32(db + l, ml, _mm256_permutevar8x32_epi32(vb, pl));
      _mm256_maskstore_epi32(di + l, ml, _mm256_permutevar8x32_epi32(vi, pl));
      r -= nr;
      _mm256_maskstore_epi32(db + r, mr, _mm256_permutevar8x32_epi32(vb, pr));
      _mm256_maskstore_epi32(di + r, mr, _mm256_permutevar8x32_epi32(vi, pr));
      l += nl;
    }
    return l;
  }
};

template <bool kBits>
void RunRangeAvx2(const uint8_t* layout, const RangeJob& job, int64_t lo, int64_t hi) {
  const int64_t m = hi - lo;
  if (m <= 0) return;
  WalkBuffers<int32_t>& w = ThreadWalkBuffers<int32_t>(m, job.T);
  const Frame& frame = *job.frame;
  const int32_t* indices = job.indices + 3 * lo;
  auto base_of = [&](int64_t i) {
    const int32_t* v = indices + 3 * i;
    return frame.Index(v[0], v[1], v[2]);
  };
  WalkTrees<int32_t>(job.splits, job.roots, job.T, m, w, base_of,
                     Avx2Partition<kBits>{layout, &frame, indices, job.reference, &TheAvx2Tables()},
                     DescentOf<kBits>(layout, frame, job, indices));
  AverageLeafRows(w.rows.data(), job.T, job.table, lo, m, job.posteriors, job.labels);
}

#pragma GCC diagnostic pop

template <bool kBits>
void RunRangeAvx512(const uint8_t* layout, const RangeJob& job, int64_t lo, int64_t hi) {
  const int64_t m = hi - lo;
  if (m <= 0) return;
  WalkBuffers<int32_t>& w = ThreadWalkBuffers<int32_t>(m, job.T);
  const Frame& frame = *job.frame;
  const int32_t* indices = job.indices + 3 * lo;
  auto base_of = [&](int64_t i) {
    const int32_t* v = indices + 3 * i;
    return frame.Index(v[0], v[1], v[2]);
  };
  WalkTrees<int32_t>(job.splits, job.roots, job.T, m, w, base_of,
                     Avx512Partition<kBits>{layout, &frame, indices, job.reference},
                     DescentOf<kBits>(layout, frame, job, indices));
  AverageLeafRowsAvx512(w.rows.data(), job.T, job.table, lo, m, job.posteriors, job.labels);
}
#endif

}  // namespace

namespace {

bool CpuHasAvx2() {
#if VOXMOCAP_HAVE_AVX512_KERNEL
  static const bool has = __builtin_cpu_supports("popcnt") && __builtin_cpu_supports("avx2");
  return has;
#else
  return false;
#endif
}

bool CpuHasAvx512() {
#if VOXMOCAP_HAVE_AVX512_KERNEL
  static const bool has = __builtin_cpu_supports("popcnt") && __builtin_cpu_supports("avx512f");
  return has;
#else
  return false;
#endif
}

// What vector_isa = kBest runs (false: the scalar kernel). The AVX2 kernel is no default:
// its 8-lane gathers lose to the scalar kernel's loads, in the kernel benchmark and in the
// whole pipeline on an AVX2-only CPU (docs/decisions.md), so a CPU without AVX-512 runs
// the scalar kernel unless VOXMOCAP_FOREST_KERNEL asks for AVX2. Read once.
bool DefaultIsa(VectorIsa* isa) {
  static const std::pair<bool, VectorIsa> chosen = [] {
    const char* cap = std::getenv("VOXMOCAP_FOREST_KERNEL");
    const std::string c = cap ? cap : "";
    if (c == "scalar") return std::make_pair(false, VectorIsa::kAvx2);
    if (c == "avx2") return std::make_pair(CpuHasAvx2(), VectorIsa::kAvx2);
    return std::make_pair(CpuHasAvx512(), VectorIsa::kAvx512);
  }();
  *isa = chosen.second;
  return chosen.first;
}

// The kernel a call runs: none (false), or the requested ISA or the best below it the CPU
// has.
bool ChooseVectorIsa(const PredictOptions& o, VectorIsa* isa) {
  if (!o.vector_kernel) return false;
  if (o.vector_isa == VectorIsa::kBest) return DefaultIsa(isa);
  if (o.vector_isa == VectorIsa::kAvx512 && CpuHasAvx512()) {
    *isa = VectorIsa::kAvx512;
    return true;
  }
  *isa = VectorIsa::kAvx2;
  return CpuHasAvx2();
}

}  // namespace

bool VectorKernelAvailable() { return CpuHasAvx2() || CpuHasAvx512(); }

const char* BestVectorKernelName() {
  VectorIsa isa = VectorIsa::kBest;
  if (!DefaultIsa(&isa)) return "scalar";
  return isa == VectorIsa::kAvx512 ? "avx512" : "avx2";
}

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
      InferenceSplit s{};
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
  if (splits_.empty()) splits_.push_back(InferenceSplit{{}, false, {}, ~0u, {-1, -1}});
}

namespace {

// Equal shares in voxel order, one a core: neighbouring voxels stay on one core. A core
// takes 1024 voxels at least: through a trained forest's ~20 levels that is about a
// millisecond, far above what starting the region costs, so the heading's sampled
// predictions (a few thousand voxels) use every core too.
template <class RunShare>
void Share(int64_t n, int threads, RunShare run_share) {
  threads = static_cast<int>(std::max<int64_t>(1, std::min<int64_t>(threads, n / 1024)));
#pragma omp parallel num_threads(threads)
  {
    const int k = omp_get_thread_num(), m = omp_get_num_threads();
    run_share(n * k / m, n * (k + 1) / m);
  }
}

template <class Grid>
void RunScalar(const Grid& grid, const RangeJob& job, int64_t n, int threads, bool position) {
  Share(n, threads, [&](int64_t lo, int64_t hi) {
    if (position) {
      RunRangeScalar<Grid, true>(grid, job, lo, hi);
    } else {
      RunRangeScalar<Grid, false>(grid, job, lo, hi);
    }
  });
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
  const int threads = ResolveThreads(options.num_threads, "predict: num_threads");
  VOXMOCAP_CHECK(options.num_trees >= 0, "predict: num_trees must be >= 0 (0: every tree), got " << options.num_trees);
  if (n == 0) return;
  VOXMOCAP_CHECK(posteriors != nullptr || labels != nullptr, "predict: no output buffers");
  GridLayout layout = options.layout;
  VOXMOCAP_CHECK(layout == GridLayout::kBitPacked || layout == GridLayout::kPaddedBytes ||
                     layout == GridLayout::kDirect || layout == GridLayout::kAuto,
                 "predict: unknown grid layout " << static_cast<int>(layout));
  VectorIsa isa = VectorIsa::kBest;
  const bool vector = ChooseVectorIsa(options, &isa) && n < (int64_t{1} << 29);
  if (layout == GridLayout::kAuto) layout = GridLayout::kBitPacked;
  const Frame frame(grid, indices, n, pad_);
  // Linear offsets are int32: a frame too large for them (never a person) probes in place.
  if (frame.Volume() >= (int64_t{1} << 31)) layout = GridLayout::kDirect;
  if (layout == GridLayout::kDirect) grid.Validate("predict in place", true);
  const int trees = options.num_trees == 0 ? num_trees() : std::min(options.num_trees, num_trees());
  const RangeJob job{&frame, splits_.data(), roots_.data(), trees, table, indices, posteriors, labels,
                     grid.reference_vox};
  if (layout == GridLayout::kDirect) {
    RunScalar(DirectGrid{&grid}, job, n, threads, uses_position_);
    return;
  }
  Scratch& scratch = ThreadScratch();
  const bool bits = layout == GridLayout::kBitPacked;
  if (bits) {
    BitGrid::Fill(grid, frame, scratch.grid, threads);
  } else {
    ByteGrid::Fill(grid, frame, scratch.grid, threads);
  }
  const uint8_t* copy = scratch.grid.data();
#if VOXMOCAP_HAVE_AVX512_KERNEL
  // (vector: the kernel's position gathers index the indices with int32, 3 * n + 2.)
  if (vector) {
    Share(n, threads, [&](int64_t lo, int64_t hi) {
      if (isa == VectorIsa::kAvx512) {
        if (bits) {
          RunRangeAvx512<true>(copy, job, lo, hi);
        } else {
          RunRangeAvx512<false>(copy, job, lo, hi);
        }
      } else if (bits) {
        RunRangeAvx2<true>(copy, job, lo, hi);
      } else {
        RunRangeAvx2<false>(copy, job, lo, hi);
      }
    });
    return;
  }
#endif
  if (bits) {
    RunScalar(BitGrid{copy}, job, n, threads, uses_position_);
  } else {
    RunScalar(ByteGrid{copy}, job, n, threads, uses_position_);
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
