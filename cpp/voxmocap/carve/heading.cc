#include "voxmocap/carve/heading.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

// Fills out->occupancy and out->indices for out->grid (same voxel size and z extent as
// `source`): each z column of the output is a copy of the source column that
// source_of(ix, iy, &sx, &sy) names, empty where that lies outside the source grid. The
// indices are written from the copied columns, in linear order, instead of by a scan of the
// whole output grid, most of which is empty.
template <typename SourceOf>
void FillColumns(const CarveResult& source, CarveResult* out, const SourceOf& source_of) {
  const GridSpec& g = source.grid;
  const Eigen::Vector3i n = out->grid.size_vox;
  out->occupancy.assign(out->grid.NumVoxels(), 0);
  std::vector<int64_t> source_column(static_cast<size_t>(n.x()) * n.y(), -1);  // -1: nothing to copy
  std::vector<int64_t> slab_start(n.x() + 1, 0);
#pragma omp parallel for schedule(static)
  for (int ix = 0; ix < n.x(); ++ix) {
    int64_t count = 0;
    for (int iy = 0; iy < n.y(); ++iy) {
      int sx = 0, sy = 0;
      source_of(ix, iy, &sx, &sy);
      if (sx < 0 || sy < 0 || sx >= g.size_vox.x() || sy >= g.size_vox.y()) continue;
      const int64_t from = g.Linear(sx, sy, 0);
      const uint8_t* column = &source.occupancy[from];
      const int64_t occupied = std::count_if(column, column + n.z(), [](uint8_t v) { return v != 0; });
      if (occupied == 0) continue;
      source_column[static_cast<size_t>(ix) * n.y() + iy] = from;
      count += occupied;
    }
    slab_start[ix + 1] = count;
  }
  for (int ix = 0; ix < n.x(); ++ix) slab_start[ix + 1] += slab_start[ix];
  out->indices.resize(3 * slab_start[n.x()]);
#pragma omp parallel for schedule(static)
  for (int ix = 0; ix < n.x(); ++ix) {
    int32_t* indices = out->indices.data() + 3 * slab_start[ix];
    for (int iy = 0; iy < n.y(); ++iy) {
      const int64_t from = source_column[static_cast<size_t>(ix) * n.y() + iy];
      if (from < 0) continue;
      uint8_t* to = &out->occupancy[out->grid.Linear(ix, iy, 0)];
      std::copy(&source.occupancy[from], &source.occupancy[from] + n.z(), to);
      indices = AppendOccupiedOfColumn(to, n.z(), ix, iy, indices);
    }
  }
}

}  // namespace

Eigen::Vector3d ToTurned(const Eigen::Vector3d& p, const Heading& h) {
  const double c = std::cos(-h.yaw_rad), s = std::sin(-h.yaw_rad);
  const double x = p.x() - h.pivot_m.x(), y = p.y() - h.pivot_m.y();
  return {c * x - s * y + h.pivot_m.x(), s * x + c * y + h.pivot_m.y(), p.z()};
}

Eigen::Vector3d FromTurned(const Eigen::Vector3d& p, const Heading& h) {
  const double c = std::cos(h.yaw_rad), s = std::sin(h.yaw_rad);
  const double x = p.x() - h.pivot_m.x(), y = p.y() - h.pivot_m.y();
  return {c * x - s * y + h.pivot_m.x(), s * x + c * y + h.pivot_m.y(), p.z()};
}

Heading EstimateHeading(const CarveResult& carved) {
  Heading h;
  const int64_t n = carved.NumOccupied();
  if (n == 0) return h;
  const GridSpec& g = carved.grid;
  int z_lo = g.size_vox.z(), z_hi = -1;
  for (int64_t v = 0; v < n; ++v) {
    z_lo = std::min(z_lo, carved.indices[3 * v + 2]);
    z_hi = std::max(z_hi, carved.indices[3 * v + 2]);
  }
  const double band_lo = z_lo + 0.55 * (z_hi - z_lo), band_hi = z_lo + 0.85 * (z_hi - z_lo);
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  Eigen::Matrix2d second = Eigen::Matrix2d::Zero();
  int64_t count = 0;
  for (int64_t v = 0; v < n; ++v) {
    const int z = carved.indices[3 * v + 2];
    if (z < band_lo || z > band_hi) continue;
    const Eigen::Vector2d p(carved.indices[3 * v], carved.indices[3 * v + 1]);
    mean += p;
    second += p * p.transpose();
    ++count;
  }
  if (count < 10) return h;
  mean /= count;
  const Eigen::Matrix2d cov = second / count - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);
  h.yaw_rad = std::atan2(major.y(), major.x());
  // The axis has no sign. The feet tell front from back: toes reach forward of the
  // ankles, so the lowest band's centroid lies ahead of the shins'. After the turn the
  // person should face -y (as anny's rest pose does): if the toes point along +n, where
  // +n becomes +y, turn half a circle more.
  Eigen::Vector2d feet = Eigen::Vector2d::Zero(), shins = Eigen::Vector2d::Zero();
  int64_t n_feet = 0, n_shins = 0;
  for (int64_t v = 0; v < n; ++v) {
    const double z = carved.indices[3 * v + 2] - z_lo;
    const Eigen::Vector2d p(carved.indices[3 * v], carved.indices[3 * v + 1]);
    if (z <= 0.06 * (z_hi - z_lo)) {
      feet += p;
      ++n_feet;
    } else if (z >= 0.12 * (z_hi - z_lo) && z <= 0.25 * (z_hi - z_lo)) {
      shins += p;
      ++n_shins;
    }
  }
  if (n_feet > 20 && n_shins > 20) {
    const Eigen::Vector2d toes = feet / n_feet - shins / n_shins;
    const Eigen::Vector2d normal(-std::sin(h.yaw_rad), std::cos(h.yaw_rad));
    if (toes.dot(normal) > 0) h.yaw_rad += M_PI;
  }
  h.yaw_rad = std::remainder(h.yaw_rad, 2 * M_PI);
  h.pivot_m = g.origin_m.head<2>() + (mean.array() + 0.5).matrix() * g.voxel_size_m;
  return h;
}

Eigen::Vector3i PositionReference(const CarveResult& carved) {
  const GridSpec& g = carved.grid;
  const int64_t n = carved.NumOccupied();
  double sx = 0, sy = 0;
  for (int64_t i = 0; i < n; ++i) {
    sx += carved.indices[3 * i];
    sy += carved.indices[3 * i + 1];
  }
  const int floor_z = static_cast<int>(std::lround(-g.origin_m.z() / g.voxel_size_m));
  if (n == 0) return {0, 0, floor_z};
  return {static_cast<int>(std::floor(sx / n + 0.5)), static_cast<int>(std::floor(sy / n + 0.5)), floor_z};
}

CarveResult TurnToHeading(const CarveResult& carved, const Heading& h) {
  const GridSpec& g = carved.grid;
  g.Validate();
  VOXMOCAP_CHECK(std::isfinite(h.yaw_rad) && h.pivot_m.allFinite(), "turn_to_heading: heading must be finite");
  CarveResult out;
  out.grid.voxel_size_m = g.voxel_size_m;
  if (carved.NumOccupied() == 0) {
    out.grid = g;
    out.occupancy.assign(g.NumVoxels(), 0);
    return out;
  }
  // The turned grid covers the turned corners of the source grid, on the same lattice.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (int corner = 0; corner < 4; ++corner) {
    const Eigen::Vector3d c = g.origin_m + Eigen::Vector3d((corner & 1) ? g.size_vox.x() : 0,
                                                           (corner & 2) ? g.size_vox.y() : 0, 0) * g.voxel_size_m;
    const Eigen::Vector3d t = ToTurned(c, h);
    lo = lo.cwiseMin(t);
    hi = hi.cwiseMax(t);
  }
  const double s = g.voxel_size_m;
  out.grid.origin_m = Eigen::Vector3d(std::floor(lo.x() / s) * s, std::floor(lo.y() / s) * s, g.origin_m.z());
  out.grid.size_vox = Eigen::Vector3i(static_cast<int>(std::ceil((hi.x() - out.grid.origin_m.x()) / s)),
                                      static_cast<int>(std::ceil((hi.y() - out.grid.origin_m.y()) / s)),
                                      g.size_vox.z());
  out.grid.Validate();
  // FromTurned's expression with its cosine and sine taken once, not once a column.
  const double c = std::cos(h.yaw_rad), sn = std::sin(h.yaw_rad);
  FillColumns(carved, &out, [&](int ix, int iy, int* sx, int* sy) {
    const Eigen::Vector3d centre = out.grid.Centre(ix, iy, 0);
    const double x = centre.x() - h.pivot_m.x(), y = centre.y() - h.pivot_m.y();
    const double src_x = c * x - sn * y + h.pivot_m.x(), src_y = sn * x + c * y + h.pivot_m.y();
    *sx = static_cast<int>(std::floor((src_x - g.origin_m.x()) / s));
    *sy = static_cast<int>(std::floor((src_y - g.origin_m.y()) / s));
  });
  return out;
}

Eigen::Vector2d PivotOnHalfVoxels(const Eigen::Vector2d& pivot_m, double voxel_size_m) {
  VOXMOCAP_CHECK(pivot_m.allFinite() && std::isfinite(voxel_size_m) && voxel_size_m > 0,
                 "pivot_on_half_voxels: pivot and voxel size must be finite, the size > 0");
  const double half = 0.5 * voxel_size_m;
  return {std::round(pivot_m.x() / half) * half, std::round(pivot_m.y() / half) * half};
}

CarveResult HalfTurn(const CarveResult& turned, const Eigen::Vector2d& pivot_m) {
  const GridSpec& g = turned.grid;
  g.Validate();
  const double s = g.voxel_size_m;
  VOXMOCAP_CHECK(pivot_m.allFinite() && (2 * pivot_m / s - (2 * pivot_m / s).array().round().matrix()).cwiseAbs().maxCoeff() < 1e-6,
                 "half_turn: the pivot (" << pivot_m.transpose() << ") must lie on the half-voxel lattice (PivotOnHalfVoxels)");
  CarveResult out;
  out.grid = g;
  // Voxel (ix, iy) of the result is voxel (nx-1-ix, ny-1-iy) of `turned` mirrored through
  // the pivot; with 2 * pivot on the lattice the result's origin is on it too.
  out.grid.origin_m.head<2>() =
      2 * pivot_m - g.origin_m.head<2>() - g.size_vox.head<2>().cast<double>() * s;
  for (int a = 0; a < 2; ++a) out.grid.origin_m[a] = std::round(out.grid.origin_m[a] / s) * s;
  const int nx = g.size_vox.x(), ny = g.size_vox.y();
  FillColumns(turned, &out, [nx, ny](int ix, int iy, int* sx, int* sy) {
    *sx = nx - 1 - ix;
    *sy = ny - 1 - iy;
  });
  return out;
}

}  // namespace voxmocap
