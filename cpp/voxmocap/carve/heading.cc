#include "voxmocap/carve/heading.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

// The columns of `out` (same voxel size and z extent as `source`): each z column of the
// output is a copy of the source column that source_of(ix, iy, &sx, &sy) names, empty where
// that lies outside the source grid or holds nothing.
template <typename SourceOf>
void MapColumns(const CarveResult& source, const ColumnRuns& runs, TurnedColumns* out, const SourceOf& source_of) {
  const GridSpec& g = source.grid;
  const Eigen::Vector3i n = out->grid.size_vox;
  out->source = &source;
  out->runs = &runs;
  out->column_start.assign(static_cast<size_t>(n.x()) * n.y(), -1);
  out->slab_voxels.assign(n.x(), 0);
#pragma omp parallel for schedule(static)
  for (int ix = 0; ix < n.x(); ++ix) {
    int64_t count = 0;
    for (int iy = 0; iy < n.y(); ++iy) {
      int sx = 0, sy = 0;
      source_of(ix, iy, &sx, &sy);
      if (sx < 0 || sy < 0 || sx >= g.size_vox.x() || sy >= g.size_vox.y()) continue;
      const int32_t occupied = runs.count[static_cast<size_t>(sx) * g.size_vox.y() + sy];
      if (occupied == 0) continue;
      out->column_start[static_cast<size_t>(ix) * n.y() + iy] = g.Linear(sx, sy, 0);
      count += occupied;
    }
    out->slab_voxels[ix] = count;
  }
  out->num_occupied = 0;
  for (int64_t count : out->slab_voxels) out->num_occupied += count;
}

// out->indices: each column's run of the source's indices with the column's own (ix, iy),
// in the output's linear order, slabs shared between the cores.
void ListOccupied(TurnedColumns* out) {
  out->listed = true;
  const Eigen::Vector3i n = out->grid.size_vox;
  const int nz = n.z();
  std::vector<int64_t> slab_start(n.x() + 1, 0);
  for (int ix = 0; ix < n.x(); ++ix) slab_start[ix + 1] = slab_start[ix] + out->slab_voxels[ix];
  out->indices.resize(3 * slab_start[n.x()]);
  const int32_t* source = out->source->indices.data();
  const ColumnRuns& runs = *out->runs;
#pragma omp parallel for schedule(static)
  for (int ix = 0; ix < n.x(); ++ix) {
    int32_t* indices = out->indices.data() + 3 * slab_start[ix];
    for (int iy = 0; iy < n.y(); ++iy) {
      const int64_t from = out->column_start[static_cast<size_t>(ix) * n.y() + iy];
      if (from < 0) continue;
      const size_t column = static_cast<size_t>(from / nz);
      const int32_t* run = source + 3 * static_cast<int64_t>(runs.first[column]);
      for (int32_t k = 0; k < runs.count[column]; ++k) {
        *indices++ = ix;
        *indices++ = iy;
        *indices++ = run[3 * k + 2];
      }
    }
  }
}

// The half turn's grid: voxel (ix, iy) of the result is voxel (nx-1-ix, ny-1-iy) of the
// turned grid mirrored through the pivot; with 2 * pivot on the lattice the result's origin
// is on it too.
GridSpec HalfTurnedGrid(const GridSpec& g, const Eigen::Vector2d& pivot_m) {
  g.Validate();
  const double s = g.voxel_size_m;
  VOXMOCAP_CHECK(pivot_m.allFinite() && (2 * pivot_m / s - (2 * pivot_m / s).array().round().matrix()).cwiseAbs().maxCoeff() < 1e-6,
                 "half_turn: the pivot (" << pivot_m.transpose() << ") must lie on the half-voxel lattice (PivotOnHalfVoxels)");
  GridSpec out = g;
  out.origin_m.head<2>() = 2 * pivot_m - g.origin_m.head<2>() - g.size_vox.head<2>().cast<double>() * s;
  for (int a = 0; a < 2; ++a) out.origin_m[a] = std::round(out.origin_m[a] / s) * s;
  return out;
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

Eigen::Vector3i PositionReference(const CarveResult& carved) { return PositionReference(carved.grid, carved.indices); }

namespace {

// The reference from the sums of the occupied voxels' x and y indices over n voxels. Integer
// sums: exact, and without a chain of floating-point additions.
Eigen::Vector3i ReferenceOfSums(const GridSpec& g, int64_t sx, int64_t sy, int64_t n) {
  const int floor_z = static_cast<int>(std::lround(-g.origin_m.z() / g.voxel_size_m));
  if (n == 0) return {0, 0, floor_z};
  const double mx = static_cast<double>(sx) / n, my = static_cast<double>(sy) / n;
  return {static_cast<int>(std::floor(mx + 0.5)), static_cast<int>(std::floor(my + 0.5)), floor_z};
}

}  // namespace

Eigen::Vector3i PositionReference(const GridSpec& g, const std::vector<int32_t>& indices) {
  const int64_t n = static_cast<int64_t>(indices.size() / 3);
  int64_t sx = 0, sy = 0;
  for (int64_t i = 0; i < n; ++i) {
    sx += indices[3 * i];
    sy += indices[3 * i + 1];
  }
  return ReferenceOfSums(g, sx, sy, n);
}

Eigen::Vector3i PositionReference(const TurnedColumns& t) {
  const int nx = t.grid.size_vox.x(), ny = t.grid.size_vox.y(), nz = t.grid.size_vox.z();
  int64_t sx = 0, sy = 0;
  for (int ix = 0; ix < nx; ++ix) {
    if (t.slab_voxels[ix] == 0) continue;
    sx += static_cast<int64_t>(ix) * t.slab_voxels[ix];
    for (int iy = 0; iy < ny; ++iy) {
      const int64_t from = t.column_start[static_cast<size_t>(ix) * ny + iy];
      if (from >= 0) sy += static_cast<int64_t>(iy) * t.runs->count[static_cast<size_t>(from / nz)];
    }
  }
  return ReferenceOfSums(t.grid, sx, sy, t.num_occupied);
}

void ListVoxels(TurnedColumns* turned) {
  if (!turned->listed) ListOccupied(turned);
}

std::vector<int32_t> EveryNthVoxel(const TurnedColumns& t, int every) {
  VOXMOCAP_CHECK(every >= 1, "every_nth_voxel: every must be >= 1, got " << every);
  std::vector<int32_t> out;
  out.reserve(3 * static_cast<size_t>((t.num_occupied + every - 1) / every));
  const int nx = t.grid.size_vox.x(), ny = t.grid.size_vox.y(), nz = t.grid.size_vox.z();
  const int32_t* source = t.source ? t.source->indices.data() : nullptr;
  // The first sampled position at or after `position` in the linear order.
  const auto next_sampled = [every](int64_t position) { return (position + every - 1) / every * every; };
  int64_t position = 0;  // of the column's first voxel in the linear order
  for (int ix = 0; ix < nx; ++ix) {
    // A slab that holds no sampled voxel is passed over whole.
    if (next_sampled(position) >= position + t.slab_voxels[ix]) {
      position += t.slab_voxels[ix];
      continue;
    }
    for (int iy = 0; iy < ny; ++iy) {
      const int64_t from = t.column_start[static_cast<size_t>(ix) * ny + iy];
      if (from < 0) continue;
      const size_t column = static_cast<size_t>(from / nz);
      const int32_t count = t.runs->count[column];
      const int32_t* run = source + 3 * static_cast<int64_t>(t.runs->first[column]);
      for (int64_t k = next_sampled(position) - position; k < count; k += every) {
        out.insert(out.end(), {ix, iy, run[3 * k + 2]});
      }
      position += count;
    }
  }
  return out;
}

ColumnRuns RunsOfColumns(const CarveResult& carved) {
  const Eigen::Vector3i n = carved.grid.size_vox;
  ColumnRuns runs;
  runs.first.assign(static_cast<size_t>(n.x()) * n.y(), 0);
  runs.count.assign(static_cast<size_t>(n.x()) * n.y(), 0);
  const int64_t voxels = carved.NumOccupied();
  for (int64_t v = 0; v < voxels; ++v) {
    const int32_t* i = &carved.indices[3 * v];
    VOXMOCAP_CHECK(i[0] >= 0 && i[0] < n.x() && i[1] >= 0 && i[1] < n.y(),
                   "turn_to_heading: voxel " << v << " lies outside the grid");
    const size_t column = static_cast<size_t>(i[0]) * n.y() + i[1];
    if (runs.count[column] == 0) runs.first[column] = static_cast<int32_t>(v);
    VOXMOCAP_CHECK(runs.first[column] + runs.count[column] == v,
                   "turn_to_heading: the carving's indices are not in linear order");
    ++runs.count[column];
  }
  return runs;
}

TurnedColumns TurnColumns(const CarveResult& carved, const ColumnRuns& runs, const Heading& h, bool list_voxels) {
  const GridSpec& g = carved.grid;
  g.Validate();
  VOXMOCAP_CHECK(std::isfinite(h.yaw_rad) && h.pivot_m.allFinite(), "turn_to_heading: heading must be finite");
  VOXMOCAP_CHECK(carved.occupancy.size() == static_cast<size_t>(g.NumVoxels()),
                 "turn_to_heading: the occupancy does not match the grid");
  VOXMOCAP_CHECK(runs.count.size() == static_cast<size_t>(g.size_vox.x()) * g.size_vox.y(),
                 "turn_to_heading: the column runs are not the carving's");
  TurnedColumns out;
  out.source = &carved;
  out.runs = &runs;
  if (carved.NumOccupied() == 0) {
    out.grid = g;
    out.column_start.assign(static_cast<size_t>(g.size_vox.x()) * g.size_vox.y(), -1);
    out.slab_voxels.assign(g.size_vox.x(), 0);
    out.listed = true;
    return out;
  }
  out.grid.voxel_size_m = g.voxel_size_m;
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
  MapColumns(carved, runs, &out, [&](int ix, int iy, int* sx, int* sy) {
    const Eigen::Vector3d centre = out.grid.Centre(ix, iy, 0);
    const double x = centre.x() - h.pivot_m.x(), y = centre.y() - h.pivot_m.y();
    const double src_x = c * x - sn * y + h.pivot_m.x(), src_y = sn * x + c * y + h.pivot_m.y();
    *sx = static_cast<int>(std::floor((src_x - g.origin_m.x()) / s));
    *sy = static_cast<int>(std::floor((src_y - g.origin_m.y()) / s));
  });
  if (list_voxels) ListOccupied(&out);
  return out;
}

TurnedColumns HalfTurnColumns(const TurnedColumns& turned, const Eigen::Vector2d& pivot_m, bool list_voxels) {
  VOXMOCAP_CHECK(turned.source != nullptr, "half_turn: the turned columns have no source");
  TurnedColumns out;
  out.grid = HalfTurnedGrid(turned.grid, pivot_m);
  out.source = turned.source;
  out.runs = turned.runs;
  const int nx = turned.grid.size_vox.x(), ny = turned.grid.size_vox.y();
  out.column_start.resize(turned.column_start.size());
  for (int ix = 0; ix < nx; ++ix) {
    const int64_t* from = &turned.column_start[static_cast<size_t>(nx - 1 - ix) * ny];
    int64_t* to = &out.column_start[static_cast<size_t>(ix) * ny];
    for (int iy = 0; iy < ny; ++iy) to[iy] = from[ny - 1 - iy];
  }
  out.slab_voxels.assign(turned.slab_voxels.rbegin(), turned.slab_voxels.rend());
  out.num_occupied = turned.num_occupied;
  if (list_voxels) ListOccupied(&out);
  return out;
}

CarveResult Materialize(const TurnedColumns& turned) {
  VOXMOCAP_CHECK(turned.source != nullptr, "materialize: the turned columns have no source");
  CarveResult out;
  out.grid = turned.grid;
  if (turned.listed) {
    out.indices = turned.indices;
  } else {
    TurnedColumns listed = turned;
    ListOccupied(&listed);
    out.indices = std::move(listed.indices);
  }
  const Eigen::Vector3i n = turned.grid.size_vox;
  out.occupancy.assign(turned.grid.NumVoxels(), 0);
  const uint8_t* source = turned.source->occupancy.data();
#pragma omp parallel for schedule(static)
  for (int ix = 0; ix < n.x(); ++ix) {
    if (turned.slab_voxels[ix] == 0) continue;
    for (int iy = 0; iy < n.y(); ++iy) {
      const int64_t from = turned.column_start[static_cast<size_t>(ix) * n.y() + iy];
      if (from >= 0) std::copy(source + from, source + from + n.z(), &out.occupancy[out.grid.Linear(ix, iy, 0)]);
    }
  }
  return out;
}

CarveResult TurnToHeading(const CarveResult& carved, const Heading& h) {
  const ColumnRuns runs = RunsOfColumns(carved);
  return Materialize(TurnColumns(carved, runs, h));
}

Eigen::Vector2d PivotOnHalfVoxels(const Eigen::Vector2d& pivot_m, double voxel_size_m) {
  VOXMOCAP_CHECK(pivot_m.allFinite() && std::isfinite(voxel_size_m) && voxel_size_m > 0,
                 "pivot_on_half_voxels: pivot and voxel size must be finite, the size > 0");
  const double half = 0.5 * voxel_size_m;
  return {std::round(pivot_m.x() / half) * half, std::round(pivot_m.y() / half) * half};
}

CarveResult HalfTurn(const CarveResult& turned, const Eigen::Vector2d& pivot_m) {
  VOXMOCAP_CHECK(turned.occupancy.size() == static_cast<size_t>(turned.grid.NumVoxels()),
                 "half_turn: the occupancy does not match the grid");
  const ColumnRuns runs = RunsOfColumns(turned);
  TurnedColumns out;
  out.grid = HalfTurnedGrid(turned.grid, pivot_m);
  const int nx = turned.grid.size_vox.x(), ny = turned.grid.size_vox.y();
  MapColumns(turned, runs, &out, [nx, ny](int ix, int iy, int* sx, int* sy) {
    *sx = nx - 1 - ix;
    *sy = ny - 1 - iy;
  });
  ListOccupied(&out);
  return Materialize(out);
}

}  // namespace voxmocap
