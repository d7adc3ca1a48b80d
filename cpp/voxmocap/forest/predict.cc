#include "voxmocap/forest/predict.h"

#include <omp.h>

#include <algorithm>
#include <cstdlib>

#include "voxmocap/core/check.h"

namespace voxmocap::forest {

namespace {

// The occupancy bit-packed along z, padded by `pad` on every side: voxel (x, y, z) is bit
// (z + pad) % 64 of word row(x, y) + (z + pad) / 64.
struct BitGrid {
  std::vector<uint64_t> words;
  int64_t sx = 0, sy = 0;  // word strides of x and y
  int pad = 0;

  BitGrid(const OccupancyView& g, int pad_vox, int threads) : pad(pad_vox) {
    const int64_t X = g.size_vox.x() + 2 * pad, Y = g.size_vox.y() + 2 * pad;
    const int64_t W = (g.size_vox.z() + 2 * pad + 63) / 64;
    sy = W;
    sx = Y * W;
    words.assign(static_cast<size_t>(X * sx), 0);
    const int nx = g.size_vox.x(), ny = g.size_vox.y(), nz = g.size_vox.z();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = 0; x < nx; ++x) {
      for (int y = 0; y < ny; ++y) {
        const uint8_t* src = g.data + (static_cast<int64_t>(x) * ny + y) * nz;
        uint64_t* dst = words.data() + (x + pad) * sx + (y + pad) * sy;
        for (int z = 0; z < nz; ++z) {
          const int zz = z + pad;
          dst[zz >> 6] |= static_cast<uint64_t>(src[z] != 0) << (zz & 63);
        }
      }
    }
  }
  // lin = dx * sx + dy * sy, precomputed per node and probe for this grid.
  int64_t Linear(int dx, int dy, int) const { return dx * sx + dy * sy; }
  struct At {
    const uint64_t* row;
    int zp;
    int operator()(int64_t lin, int, int, int dz) const {
      const int zz = zp + dz;
      return static_cast<int>((row[lin + (zz >> 6)] >> (zz & 63)) & 1u);
    }
  };
  At Voxel(int x, int y, int z) const { return {words.data() + (x + pad) * sx + (y + pad) * sy, z + pad}; }
};

// The occupancy as bytes, padded: one load a probe, eight times the memory.
struct ByteGrid {
  std::vector<uint8_t> bytes;
  int64_t sx = 0, sy = 0;
  int pad = 0;

  ByteGrid(const OccupancyView& g, int pad_vox, int threads) : pad(pad_vox) {
    const int64_t X = g.size_vox.x() + 2 * pad, Y = g.size_vox.y() + 2 * pad, Z = g.size_vox.z() + 2 * pad;
    sy = Z;
    sx = Y * Z;
    bytes.assign(static_cast<size_t>(X * sx), 0);
    const int nx = g.size_vox.x(), ny = g.size_vox.y(), nz = g.size_vox.z();
#pragma omp parallel for num_threads(threads) schedule(static)
    for (int x = 0; x < nx; ++x) {
      for (int y = 0; y < ny; ++y) {
        const uint8_t* src = g.data + (static_cast<int64_t>(x) * ny + y) * nz;
        uint8_t* dst = bytes.data() + (x + pad) * sx + (y + pad) * sy + pad;
        for (int z = 0; z < nz; ++z) dst[z] = src[z] != 0;
      }
    }
  }
  int64_t Linear(int dx, int dy, int dz) const { return dx * sx + dy * sy + dz; }
  struct At {
    const uint8_t* p;
    int operator()(int64_t lin, int, int, int) const { return p[lin]; }
  };
  At Voxel(int x, int y, int z) const { return {bytes.data() + (x + pad) * sx + (y + pad) * sy + z + pad}; }
};

// The caller's bytes with a bounds check a probe.
struct DirectGrid {
  const OccupancyView& g;
  int64_t Linear(int, int, int) const { return 0; }
  struct At {
    const OccupancyView* g;
    int x, y, z;
    int operator()(int64_t, int dx, int dy, int dz) const { return g->Occupied(x + dx, y + dy, z + dz); }
  };
  At Voxel(int x, int y, int z) const { return {&g, x, y, z}; }
};

}  // namespace

VoxelForestPredictor::VoxelForestPredictor(const Forest& forest) {
  forest.Validate();
  VOXMOCAP_CHECK(forest.feature_kind == FeatureKind::kVoxelOccupancy5, "predict: not a voxel-feature forest");
  num_classes_ = forest.num_classes;
  int32_t leaf_base = 0;
  for (const Tree& tree : forest.trees) {
    const int32_t base = static_cast<int32_t>(nodes_.size());
    roots_.push_back(base);
    for (size_t i = 0; i < tree.nodes.size(); ++i) {
      const Node& n = tree.nodes[i];
      FastNode f{};
      if (n.leaf >= 0) {
        f.is_leaf = 1;
        f.next = leaf_base + n.leaf;
      } else {
        f.is_leaf = 0;
        f.next = base + n.left;
        f.left_bins = n.left_bins;
        for (int k = 0; k < kVoxelParamsPerNode; ++k) {
          const int d = static_cast<int>(tree.params[i * kVoxelParamsPerNode + k]);
          f.d[k] = static_cast<int8_t>(d);  // |d| <= kMaxWindowVox / 2 = 127, checked by Validate
          pad_ = std::max(pad_, std::abs(d));
        }
      }
      nodes_.push_back(f);
    }
    leaf_posteriors_.insert(leaf_posteriors_.end(), tree.leaf_posteriors.begin(), tree.leaf_posteriors.end());
    leaf_base += static_cast<int32_t>(tree.NumLeaves(num_classes_));
  }
}

template <class Grid>
void VoxelForestPredictor::Run(const Grid& grid, const int32_t* indices, int64_t n, float* posteriors,
                               uint8_t* labels, int threads) const {
  const int C = num_classes_;
  const float num_trees = static_cast<float>(roots_.size());
  // Blocks of voxels go through one tree after the other, so that a tree's top levels stay
  // in cache, and voxels that are neighbours in the grid follow similar paths together.
  constexpr int64_t kBlock = 2048;
  const int64_t blocks = (n + kBlock - 1) / kBlock;
  const FastNode* nodes = nodes_.data();
  // Each probe's offset in this grid's layout, once per call rather than once per probe.
  std::vector<int64_t> linear(nodes_.size() * kVoxelFeatureTests);
  for (size_t i = 0; i < nodes_.size(); ++i) {
    for (int k = 0; k < kVoxelFeatureTests; ++k) {
      const int8_t* d = nodes_[i].d + 3 * k;
      linear[i * kVoxelFeatureTests + k] = grid.Linear(d[0], d[1], d[2]);
    }
  }
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int64_t b = 0; b < blocks; ++b) {
    const int64_t lo = b * kBlock, hi = std::min(n, lo + kBlock);
    std::fill(posteriors + lo * C, posteriors + hi * C, 0.0f);
    for (const int32_t root : roots_) {
      // kLanes voxels descend together, one level a round: each descent is a chain of
      // dependent loads (node, probes, next node), so interleaving independent chains
      // hides their latency.
      constexpr int kLanes = 16;
      for (int64_t i0 = lo; i0 < hi; i0 += kLanes) {
        const int lanes = static_cast<int>(std::min<int64_t>(kLanes, hi - i0));
        typename Grid::At at[kLanes];
        const FastNode* cur[kLanes];
        for (int g = 0; g < lanes; ++g) {
          const int32_t* v = indices + 3 * (i0 + g);
          at[g] = grid.Voxel(v[0], v[1], v[2]);
          cur[g] = nodes + root;
        }
        bool active = !nodes[root].is_leaf;
        while (active) {
          active = false;
          for (int g = 0; g < lanes; ++g) {
            const FastNode* node = cur[g];
            if (node->is_leaf) continue;
            const int8_t* d = node->d;
            const int64_t* l = linear.data() + (node - nodes) * kVoxelFeatureTests;
            const auto& a = at[g];
            const int code = a(l[0], d[0], d[1], d[2]) | a(l[1], d[3], d[4], d[5]) << 1 |
                             a(l[2], d[6], d[7], d[8]) << 2 | a(l[3], d[9], d[10], d[11]) << 3 |
                             a(l[4], d[12], d[13], d[14]) << 4;
            node = nodes + node->next + (((node->left_bins >> code) & 1u) ^ 1u);
            cur[g] = node;
            active |= !node->is_leaf;
          }
        }
        for (int g = 0; g < lanes; ++g) {
          const float* row = leaf_posteriors_.data() + static_cast<int64_t>(cur[g]->next) * C;
          float* out = posteriors + (i0 + g) * C;
          for (int c = 0; c < C; ++c) out[c] += row[c];
        }
      }
    }
    // The same operations in the same order as the reference: sum over trees, then divide.
    for (int64_t i = lo; i < hi; ++i) {
      float* out = posteriors + i * C;
      int best = 0;
      for (int c = 0; c < C; ++c) {
        out[c] = out[c] / num_trees;
        if (out[c] > out[best]) best = c;
      }
      labels[i] = static_cast<uint8_t>(best);
    }
  }
}

void VoxelForestPredictor::Predict(const OccupancyView& grid, const int32_t* indices, int64_t n, float* posteriors,
                                   uint8_t* labels, const PredictOptions& options) const {
  CheckPredictInputs(grid, indices, n);
  VOXMOCAP_CHECK(options.num_threads >= 0, "predict: num_threads must be >= 0");
  if (n == 0) return;
  VOXMOCAP_CHECK(posteriors != nullptr && labels != nullptr, "predict: no output buffers");
  const int threads = options.num_threads > 0 ? options.num_threads : std::max(1, omp_get_max_threads());
  switch (options.layout) {
    case GridLayout::kBitPacked:
      Run(BitGrid(grid, pad_, threads), indices, n, posteriors, labels, threads);
      return;
    case GridLayout::kPaddedBytes:
      Run(ByteGrid(grid, pad_, threads), indices, n, posteriors, labels, threads);
      return;
    case GridLayout::kDirect:
      Run(DirectGrid{grid}, indices, n, posteriors, labels, threads);
      return;
  }
  VOXMOCAP_CHECK(false, "predict: unknown grid layout " << static_cast<int>(options.layout));
}

}  // namespace voxmocap::forest
