// A carved person turned about the vertical to a canonical heading, so the forest's
// axis-aligned probes meet bodies in one orientation (up to a half turn) instead of all
// of them: the voxel feature is not rotation invariant, and learning every heading from
// data costs far more training than this resampling costs at run time.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/carve/carver.h"

namespace voxmocap {

struct Heading {
  double yaw_rad = 0.0;  // the shoulder axis's direction; turning by -yaw_rad makes the person face -y
  Eigen::Vector2d pivot_m = Eigen::Vector2d::Zero();   // the horizontal centroid it turns about
};

// The heading of a standing person: the major horizontal axis of the voxels in the
// shoulder band (55-85% of the person's height), which runs shoulder to shoulder, with
// front and back told apart by the feet (toes ahead of the shins). A pose without a clear
// foot cue (feet off the floor, lying) keeps a half-turn ambiguity.
Heading EstimateHeading(const CarveResult& carved);

// `carved` turned by -heading.yaw_rad about the vertical through heading.pivot_m, resampled
// (nearest voxel, by inverse mapping, so no holes) into a new grid of the same voxel size:
// in the result the shoulder axis runs along x.
CarveResult TurnToHeading(const CarveResult& carved, const Heading& heading);

// A carving turned to a heading with its voxels not copied: each column of the turned grid
// names the column of the source carving it is a copy of, and the occupied voxels are listed
// as the copy would list them. What the heading's search turns and measures several times a
// frame, where each copy would write a grid mostly empty; Materialize makes the copy. A view:
// the source carving must outlive it, unchanged.
// Where each column's voxels lie in a carving's indices, which list them column by column:
// what lets a turn list its voxels without reading the grid.
struct ColumnRuns {
  std::vector<int32_t> first, count;  // per column ix * ny + iy, in voxels of the indices
};
ColumnRuns RunsOfColumns(const CarveResult& carved);

struct TurnedColumns {
  GridSpec grid;                       // the turned grid (same voxel size and z extent)
  const CarveResult* source = nullptr;
  const ColumnRuns* runs = nullptr;    // the source's
  std::vector<int64_t> column_start;   // per column ix * ny + iy: source.grid.Linear(sx, sy, 0), or -1 (empty)
  std::vector<int64_t> slab_voxels;    // per x slab: its occupied voxels
  int64_t num_occupied = 0;
  // Occupied voxels (ix, iy, iz) in the turned grid's linear order; empty until listed
  // (list_voxels below, ListVoxels).
  std::vector<int32_t> indices;
  bool listed = false;
  int64_t NumOccupied() const { return num_occupied; }
};

// TurnToHeading's result as columns of `carved`, whose runs are `runs` (both must outlive it).
// Without list_voxels the occupied voxels are not listed: a candidate turn that is only
// sampled (EveryNthVoxel) and measured from (PositionReference) needs no list of them.
TurnedColumns TurnColumns(const CarveResult& carved, const ColumnRuns& runs, const Heading& heading,
                          bool list_voxels = true);

// HalfTurn's result as columns of the same source.
TurnedColumns HalfTurnColumns(const TurnedColumns& turned, const Eigen::Vector2d& pivot_m, bool list_voxels = true);

// Lists the occupied voxels of columns turned without them (nothing if listed).
void ListVoxels(TurnedColumns* turned);

// Every `every`-th occupied voxel of the turned carving in its linear order, the 0th first
// (indices, 3 a voxel): what the listed indices hold at 0, every, 2 * every..., read from
// the columns.
std::vector<int32_t> EveryNthVoxel(const TurnedColumns& turned, int every);

// The turned carving with its voxels copied out (listing them if they are not).
CarveResult Materialize(const TurnedColumns& turned);

// The pivot moved to the nearest point of the half-voxel lattice (multiples of half a voxel
// in x and y), about which a turned grid's half turn is an exact mirror of its voxels.
Eigen::Vector2d PivotOnHalfVoxels(const Eigen::Vector2d& pivot_m, double voxel_size_m);

// A carving turned about `pivot_m` (which PivotOnHalfVoxels gives) turned half a circle
// more about it: the same voxels as TurnToHeading with yaw + pi, found by mirroring the
// grid's columns instead of resampling it.
CarveResult HalfTurn(const CarveResult& turned, const Eigen::Vector2d& pivot_m);

// The grid index that the forest's position tests measure from (forest.h, kPositionTest):
// x and y the centroid of the occupied voxels, rounded (for a turned carving, the pivot it was
// turned about, up to resampling), z the floor (world z = 0). Training and capture both take
// it from the grid the forest sees, so that it means the same in both. (0, 0, floor) for an
// empty carving.
Eigen::Vector3i PositionReference(const CarveResult& carved);
Eigen::Vector3i PositionReference(const GridSpec& grid, const std::vector<int32_t>& indices);
// The same of a turned carving, from its columns (listed or not).
Eigen::Vector3i PositionReference(const TurnedColumns& turned);

// World point of a point in the turned frame, and back.
Eigen::Vector3d FromTurned(const Eigen::Vector3d& p, const Heading& h);
Eigen::Vector3d ToTurned(const Eigen::Vector3d& p, const Heading& h);

}  // namespace voxmocap
