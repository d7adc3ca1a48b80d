// A carved person turned about the vertical to a canonical heading, so the forest's
// axis-aligned probes meet bodies in one orientation (up to a half turn) instead of all
// of them: the voxel feature is not rotation invariant, and learning every heading from
// data costs far more training than this resampling costs at run time.
#pragma once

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

// World point of a point in the turned frame, and back.
Eigen::Vector3d FromTurned(const Eigen::Vector3d& p, const Heading& h);
Eigen::Vector3d ToTurned(const Eigen::Vector3d& p, const Heading& h);

}  // namespace voxmocap
