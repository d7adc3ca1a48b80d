// The forest's voxels grouped into blocks (sx x sy x sz voxels): one voxel a block is
// classified and every occupied voxel of the block takes its posteriors. Mean shift pools
// the posterior mass into cells of several voxels anyway (MeanShiftConfig::coarse_cell_m),
// so a part boundary moved by less than a block changes little there, while the forest,
// whose cost is one walk a voxel, walks a fraction of them. Mean shift may then run on the
// blocks too (BlockCells): each block one cell at its voxels' centroid, weighing as many
// voxels as it holds.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmocap/carve/carver.h"

namespace voxmocap {

struct VoxelBlocks {
  // (ix, iy, iz) of one occupied voxel a block, in the order of the blocks' first voxels.
  std::vector<int32_t> representatives;
  // For each occupied voxel of the carving (indices order): its block's representative.
  std::vector<int32_t> block_of;
  int64_t NumBlocks() const { return static_cast<int64_t>(representatives.size() / 3); }
};

// Each side of a block in [1, 8] voxels, and the carving's indices in linear order, as
// carving and turning write them (std::invalid_argument otherwise); (1, 1, 1) makes every
// voxel its own block. Blocks are aligned to the grid's voxel (0, 0, 0). The voxel a
// block is represented by steps through the block's positions from one block to the next
// (where that voxel is empty: the block's first occupied voxel in linear order), so that the
// classified voxels form an even lattice with no bias towards one corner.
VoxelBlocks GroupIntoBlocks(const CarveResult& carved, const std::array<int, 3>& block_vox);

// rows: NumBlocks() x k floats (the representatives' posteriors); out: one row a voxel.
void SpreadBlockRows(const VoxelBlocks& blocks, const float* rows, int k, float* out);

// Each block as one cell for mean shift: the centroid of its occupied voxels' centres (world
// metres, float x, y, z a block, as OccupiedCentres writes a voxel's) and the number of its
// voxels (MeanShiftConfig's cell_voxels). The block's mass, which its voxels would put at their
// own places, is put at their centroid: the first moments, which mean shift sums, are the same
// for a window that holds the whole block.
void BlockCells(const CarveResult& carved, const VoxelBlocks& blocks, std::vector<float>* centres_m,
                std::vector<float>* voxels);

}  // namespace voxmocap
