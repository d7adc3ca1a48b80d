#include "voxmocap/carve/voxel_grid.h"

#include <cmath>

#include "voxmocap/core/check.h"

namespace voxmocap {

void GridSpec::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0,
                 "grid.voxel_size_m: must be positive, got " << voxel_size_m);
  VOXMOCAP_CHECK(origin_m.allFinite(), "grid.origin_m: must be finite");
  VOXMOCAP_CHECK((size_vox.array() > 0).all(), "grid.size_vox: every dimension must be positive, got "
                                                   << size_vox.transpose());
  // Bounded axis by axis before the product, which would overflow int64 (2^21 x 2^21 x 2^22
  // wraps to 0 voxels) and pass.
  const int64_t nx = size_vox.x(), ny = size_vox.y(), nz = size_vox.z();
  VOXMOCAP_CHECK(nx <= kMaxVoxels / ny && nx * ny <= kMaxVoxels / nz,
                 "grid.size_vox: " << size_vox.transpose() << " is " << static_cast<double>(nx) * ny * nz
                                   << " voxels, more than the limit of " << kMaxVoxels);
}

GridSpec GridAroundPoints(const std::vector<Eigen::Vector3f>& points, double voxel_size_m,
                          double padding_m) {
  VOXMOCAP_CHECK(!points.empty(), "GridAroundPoints: no points");
  Eigen::Vector3d lo = points[0].cast<double>(), hi = lo;
  for (const auto& p : points) {
    lo = lo.cwiseMin(p.cast<double>());
    hi = hi.cwiseMax(p.cast<double>());
  }
  return GridAroundBox(lo, hi, voxel_size_m, padding_m);
}

GridSpec GridAroundBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double voxel_size_m, double padding_m) {
  VOXMOCAP_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0,
                 "GridAroundPoints: voxel_size_m must be positive, got " << voxel_size_m);
  VOXMOCAP_CHECK(std::isfinite(padding_m) && padding_m >= 0,
                 "GridAroundPoints: padding_m must be >= 0, got " << padding_m);
  VOXMOCAP_CHECK(lo.allFinite() && hi.allFinite(), "GridAroundPoints: points must be finite");
  GridSpec grid;
  grid.voxel_size_m = voxel_size_m;
  for (int a = 0; a < 3; ++a) {
    const double first = std::floor((lo[a] - padding_m) / voxel_size_m);
    const double last = std::ceil((hi[a] + padding_m) / voxel_size_m);
    VOXMOCAP_CHECK(last - first < 1e6, "GridAroundPoints: the points span "
                                           << (hi[a] - lo[a]) << " m along axis " << a);
    grid.origin_m[a] = first * voxel_size_m;
    grid.size_vox[a] = static_cast<int>(last - first);
  }
  grid.Validate();
  return grid;
}

}  // namespace voxmocap
