#include "voxmocap/pipeline/voxel_blocks.h"

#include <gtest/gtest.h>

#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "voxmocap/carve/carver.h"

namespace voxmocap {
namespace {

// A random occupancy of a 13 x 9 x 11 grid (sides that no block size divides) and its indices.
CarveResult RandomCarving(unsigned seed, double fill) {
  CarveResult c;
  c.grid.size_vox = Eigen::Vector3i(13, 9, 11);
  c.occupancy.assign(static_cast<size_t>(c.grid.NumVoxels()), 0);
  std::mt19937 rng(seed);
  std::bernoulli_distribution occupied(fill);
  for (auto& o : c.occupancy) o = occupied(rng) ? 1 : 0;
  c.indices = OccupiedIndices(c.occupancy, c.grid.size_vox, 1);
  return c;
}

TEST(VoxelBlocks, EveryVoxelIsRepresentedByAnOccupiedVoxelOfItsOwnBlock) {
  for (double fill : {0.05, 0.5, 1.0}) {
    const CarveResult c = RandomCarving(7, fill);
    for (const std::array<int, 3> shape : {std::array<int, 3>{2, 2, 1}, {2, 2, 2}, {3, 1, 2}, {8, 8, 8}}) {
      const VoxelBlocks b = GroupIntoBlocks(c, shape);
      ASSERT_EQ(b.block_of.size(), static_cast<size_t>(c.NumOccupied()));
      std::set<std::tuple<int, int, int>> blocks_seen;
      std::map<int, std::tuple<int, int, int>> block_cell;
      for (int64_t v = 0; v < c.NumOccupied(); ++v) {
        const int32_t* p = &c.indices[3 * v];
        const auto cell = std::make_tuple(p[0] / shape[0], p[1] / shape[1], p[2] / shape[2]);
        blocks_seen.insert(cell);
        const int r = b.block_of[v];
        ASSERT_GE(r, 0);
        ASSERT_LT(r, b.NumBlocks());
        const int32_t* q = &b.representatives[3 * r];
        EXPECT_EQ(std::make_tuple(q[0] / shape[0], q[1] / shape[1], q[2] / shape[2]), cell);
        EXPECT_EQ(c.occupancy[c.grid.Linear(q[0], q[1], q[2])], 1);
        auto [it, fresh] = block_cell.emplace(r, cell);
        EXPECT_TRUE(fresh || it->second == cell) << "one representative for two blocks";
      }
      // One representative a block with an occupied voxel, no more.
      EXPECT_EQ(static_cast<size_t>(b.NumBlocks()), blocks_seen.size());
    }
  }
}

TEST(VoxelBlocks, FullBlocksAreSampledAtEveryPositionAlike) {
  // A full grid: the representatives step through the positions of a block, so each of a
  // 2 x 2 x 1 block's four positions is taken by about a quarter of the blocks.
  const CarveResult c = RandomCarving(1, 1.0);
  const VoxelBlocks b = GroupIntoBlocks(c, {2, 2, 1});
  std::map<std::pair<int, int>, int> count;
  for (int64_t r = 0; r < b.NumBlocks(); ++r) {
    const int32_t* q = &b.representatives[3 * r];
    if (q[0] < 12 && q[1] < 8) ++count[{q[0] % 2, q[1] % 2}];  // whole blocks only
  }
  ASSERT_EQ(count.size(), 4u);
  const int whole = 6 * 4 * 11;
  for (const auto& [position, n] : count) EXPECT_NEAR(n, whole / 4, 2) << position.first << "," << position.second;
}

TEST(VoxelBlocks, OneVoxelBlocksAreTheVoxelsThemselves) {
  const CarveResult c = RandomCarving(3, 0.3);
  const VoxelBlocks b = GroupIntoBlocks(c, {1, 1, 1});
  EXPECT_EQ(b.representatives, c.indices);
  for (size_t v = 0; v < b.block_of.size(); ++v) EXPECT_EQ(b.block_of[v], static_cast<int32_t>(v));
}

TEST(VoxelBlocks, SpreadGivesEachVoxelItsBlocksRow) {
  const CarveResult c = RandomCarving(5, 0.4);
  const VoxelBlocks b = GroupIntoBlocks(c, {2, 2, 2});
  const int k = 3;
  std::vector<float> rows(static_cast<size_t>(b.NumBlocks()) * k);
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<float>(i);
  std::vector<float> out(b.block_of.size() * k, -1.0f);
  SpreadBlockRows(b, rows.data(), k, out.data());
  for (size_t v = 0; v < b.block_of.size(); ++v) {
    for (int j = 0; j < k; ++j) EXPECT_EQ(out[v * k + j], rows[b.block_of[v] * k + j]);
  }
}

// A block as a cell: the centroid of its voxels' centres and their count, so that the cells
// hold every voxel once and put the blocks' first moments where the voxels have them;
// one-voxel blocks are the voxels' own centres.
TEST(VoxelBlocks, BlockCellsAreTheCentroidAndCountOfEachBlocksVoxels) {
  CarveResult c = RandomCarving(9, 0.45);
  c.grid.origin_m = Eigen::Vector3d(-0.4, 0.2, 0.0);
  c.grid.voxel_size_m = 0.01;
  for (const std::array<int, 3> shape : {std::array<int, 3>{2, 2, 3}, {1, 1, 1}, {3, 1, 2}}) {
    const VoxelBlocks b = GroupIntoBlocks(c, shape);
    std::vector<float> centres, voxels;
    BlockCells(c, b, &centres, &voxels);
    ASSERT_EQ(voxels.size(), static_cast<size_t>(b.NumBlocks()));
    ASSERT_EQ(centres.size(), 3 * voxels.size());
    std::vector<Eigen::Vector3d> sum(voxels.size(), Eigen::Vector3d::Zero());
    std::vector<int> count(voxels.size(), 0);
    for (int64_t v = 0; v < c.NumOccupied(); ++v) {
      sum[b.block_of[v]] += c.grid.Centre(c.indices[3 * v], c.indices[3 * v + 1], c.indices[3 * v + 2]);
      ++count[b.block_of[v]];
    }
    double total = 0;
    for (size_t k = 0; k < voxels.size(); ++k) {
      EXPECT_EQ(voxels[k], static_cast<float>(count[k]));
      total += voxels[k];
      for (int a = 0; a < 3; ++a) EXPECT_NEAR(centres[3 * k + a], sum[k][a] / count[k], 1e-6);
    }
    EXPECT_EQ(total, static_cast<double>(c.NumOccupied()));
    if (shape == std::array<int, 3>{1, 1, 1}) EXPECT_EQ(centres, OccupiedCentres(c));
  }
  VoxelBlocks wrong = GroupIntoBlocks(c, {2, 2, 3});
  wrong.block_of.pop_back();
  std::vector<float> centres, voxels;
  EXPECT_THROW(BlockCells(c, wrong, &centres, &voxels), std::invalid_argument);
}

TEST(VoxelBlocks, SizesOutsideOneToEightAndMalformedCarvingsAreRefused) {
  const CarveResult c = RandomCarving(2, 0.2);
  EXPECT_THROW(GroupIntoBlocks(c, {0, 1, 1}), std::invalid_argument);
  EXPECT_THROW(GroupIntoBlocks(c, {2, 9, 2}), std::invalid_argument);
  CarveResult outside = c;
  outside.indices.insert(outside.indices.end(), {13, 0, 0});
  EXPECT_THROW(GroupIntoBlocks(outside, {2, 2, 1}), std::invalid_argument);
  CarveResult unordered = c;
  std::swap_ranges(unordered.indices.begin(), unordered.indices.begin() + 3, unordered.indices.end() - 3);
  EXPECT_THROW(GroupIntoBlocks(unordered, {2, 2, 1}), std::invalid_argument);
  CarveResult short_grid = c;
  short_grid.occupancy.pop_back();
  EXPECT_THROW(GroupIntoBlocks(short_grid, {2, 2, 1}), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
