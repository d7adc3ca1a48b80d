// A regular voxel grid in the world frame, aligned to multiples of the voxel size so that
// grids of different frames share one lattice.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace voxmocap {

struct GridSpec {
  Eigen::Vector3d origin_m = Eigen::Vector3d::Zero();  // corner of voxel (0, 0, 0)
  Eigen::Vector3i size_vox = Eigen::Vector3i::Zero();  // nx, ny, nz
  double voxel_size_m = 0.01;

  // Valid only for a validated grid (Validate bounds the product).
  int64_t NumVoxels() const {
    return static_cast<int64_t>(size_vox.x()) * size_vox.y() * size_vox.z();
  }
  // Linear index of voxel (ix, iy, iz): x slowest, z fastest (numpy shape (nx, ny, nz)).
  int64_t Linear(int ix, int iy, int iz) const {
    return (static_cast<int64_t>(ix) * size_vox.y() + iy) * size_vox.z() + iz;
  }
  Eigen::Vector3d Centre(int ix, int iy, int iz) const {
    return {origin_m.x() + (ix + 0.5) * voxel_size_m, origin_m.y() + (iy + 0.5) * voxel_size_m,
            origin_m.z() + (iz + 0.5) * voxel_size_m};
  }
  // Throws std::invalid_argument for a non-positive or non-finite size, or a grid larger
  // than kMaxVoxels.
  void Validate() const;
};

// Beyond this a grid is a configuration error (a stray point far away), not a person.
constexpr int64_t kMaxVoxels = int64_t{1} << 27;

// The grid that covers `points` plus `padding_m` on every side, snapped to the lattice
// of `voxel_size_m`. Throws std::invalid_argument when there are no points.
GridSpec GridAroundPoints(const std::vector<Eigen::Vector3f>& points, double voxel_size_m,
                          double padding_m);

// The same grid from the points' box (lo, hi): what GridAroundPoints makes of points whose
// smallest box that is.
GridSpec GridAroundBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double voxel_size_m, double padding_m);

}  // namespace voxmocap
