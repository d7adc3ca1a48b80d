#include "voxmocap/pipeline/voxel_blocks.h"

#include <cstring>

#include "voxmocap/core/check.h"

namespace voxmocap {

VoxelBlocks GroupIntoBlocks(const CarveResult& carved, const std::array<int, 3>& block_vox) {
  const int sx = block_vox[0], sy = block_vox[1], sz = block_vox[2];
  for (int s : block_vox) {
    VOXMOCAP_CHECK(s >= 1 && s <= 8, "voxel blocks: each side must be in [1, 8] voxels, got " << s);
  }
  VOXMOCAP_CHECK(carved.indices.size() % 3 == 0, "voxel blocks: indices are not (ix, iy, iz) triples");
  VoxelBlocks out;
  const int64_t n = carved.NumOccupied();
  out.block_of.resize(static_cast<size_t>(n));
  if (sx == 1 && sy == 1 && sz == 1) {
    out.representatives = carved.indices;
    for (int64_t v = 0; v < n; ++v) out.block_of[v] = static_cast<int32_t>(v);
    return out;
  }
  const Eigen::Vector3i& size = carved.grid.size_vox;
  VOXMOCAP_CHECK(carved.occupancy.size() == static_cast<size_t>(carved.grid.NumVoxels()),
                 "voxel blocks: the occupancy does not match the grid");
  const int64_t by = (size.y() + sy - 1) / sy, bz = (size.z() + sz - 1) / sz;
  // The indices come in linear order (x slowest), so a block's voxels all lie in one run of
  // sx x slabs: the block numbers of the current run need a table of one slab's blocks only
  // (small enough for the cache), cleared where it was written when the next run starts.
  std::vector<int32_t> slot(static_cast<size_t>(by * bz), -1);
  // Each coordinate's block coordinate, looked up: a division a coordinate would cost more
  // than the rest of the loop.
  auto divided = [](int count, int side) {
    std::vector<int32_t> q(static_cast<size_t>(count));
    for (int i = 0; i < count; ++i) q[i] = i / side;
    return q;
  };
  const std::vector<int32_t> qx = divided(size.x(), sx), qy = divided(size.y(), sy), qz = divided(size.z(), sz);
  std::vector<int32_t> written;
  // At most one block a voxel: written in place, trimmed at the end.
  out.representatives.resize(static_cast<size_t>(3 * n));
  int32_t* rep = out.representatives.data();
  int32_t num_blocks = 0;
  int current_run = -1;
  const int32_t* idx = carved.indices.data();
  for (int64_t v = 0; v < n; ++v) {
    const int32_t x = idx[3 * v], y = idx[3 * v + 1], z = idx[3 * v + 2];
    VOXMOCAP_CHECK(x >= 0 && x < size.x() && y >= 0 && y < size.y() && z >= 0 && z < size.z(),
                   "voxel blocks: voxel (" << x << ", " << y << ", " << z << ") is outside the grid");
    if (qx[x] != current_run) {
      VOXMOCAP_CHECK(qx[x] > current_run, "voxel blocks: the indices are not in linear order");
      for (int32_t w : written) slot[static_cast<size_t>(w)] = -1;
      written.clear();
      current_run = qx[x];
    }
    const int32_t cell = static_cast<int32_t>(qy[y] * bz + qz[z]);
    int32_t& s = slot[static_cast<size_t>(cell)];
    if (s < 0) {
      s = num_blocks++;
      written.push_back(cell);
      rep[3 * s] = x;
      rep[3 * s + 1] = y;
      rep[3 * s + 2] = z;
    }
    out.block_of[v] = s;
  }
  out.representatives.resize(static_cast<size_t>(3) * num_blocks);
  // The stepped position: block (cx, cy, cz) takes its k-th voxel, k = cx + 2 cy + 3 cz
  // (mod the block's volume), so neighbouring blocks sample different positions.
  const int per = sx * sy * sz;
  std::vector<std::array<int, 3>> position(static_cast<size_t>(per));
  for (int k = 0; k < per; ++k) position[k] = {k % sx, (k / sx) % sy, k / (sx * sy)};
  for (int64_t b = 0; b < out.NumBlocks(); ++b) {
    int32_t* r = &out.representatives[3 * b];
    const int cx = qx[r[0]], cy = qy[r[1]], cz = qz[r[2]];
    const std::array<int, 3>& o = position[(cx + 2 * cy + 3 * cz) % per];
    const int x = cx * sx + o[0], y = cy * sy + o[1], z = cz * sz + o[2];
    if (x < size.x() && y < size.y() && z < size.z() && carved.occupancy[carved.grid.Linear(x, y, z)] != 0) {
      r[0] = x;
      r[1] = y;
      r[2] = z;
    }
  }
  return out;
}

void SpreadBlockRows(const VoxelBlocks& blocks, const float* rows, int k, float* out) {
  const size_t bytes = sizeof(float) * static_cast<size_t>(k);
  for (size_t v = 0; v < blocks.block_of.size(); ++v) {
    std::memcpy(out + v * k, rows + static_cast<size_t>(blocks.block_of[v]) * k, bytes);
  }
}

void BlockCells(const CarveResult& carved, const VoxelBlocks& blocks, std::vector<float>* centres_m,
                std::vector<float>* voxels) {
  const int64_t n = carved.NumOccupied(), m = blocks.NumBlocks();
  VOXMOCAP_CHECK(static_cast<int64_t>(blocks.block_of.size()) == n,
                 "voxel blocks: " << blocks.block_of.size() << " voxels' blocks for a carving of " << n);
  std::vector<double> sums(static_cast<size_t>(4 * m), 0.0);  // x, y, z, voxels
  for (int64_t v = 0; v < n; ++v) {
    const int32_t b = blocks.block_of[v];
    VOXMOCAP_CHECK(b >= 0 && b < m, "voxel blocks: voxel " << v << " has block " << b << " of " << m);
    const Eigen::Vector3d p = carved.grid.Centre(carved.indices[3 * v], carved.indices[3 * v + 1], carved.indices[3 * v + 2]);
    double* s = &sums[4 * static_cast<size_t>(b)];
    s[0] += p.x();
    s[1] += p.y();
    s[2] += p.z();
    s[3] += 1.0;
  }
  centres_m->resize(static_cast<size_t>(3 * m));
  voxels->resize(static_cast<size_t>(m));
  for (int64_t b = 0; b < m; ++b) {
    const double* s = &sums[4 * static_cast<size_t>(b)];
    for (int a = 0; a < 3; ++a) (*centres_m)[3 * b + a] = static_cast<float>(s[a] / s[3]);
    (*voxels)[b] = static_cast<float>(s[3]);
  }
}

}  // namespace voxmocap
