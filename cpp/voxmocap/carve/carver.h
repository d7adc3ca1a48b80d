// Voxel carving (paper, section IV.A): a voxel of person k survives only if every sensor
// that sees it agrees: it projects on a pixel of person k (silhouette test) and is not in
// front of that pixel's measured depth by more than a tolerance (free-space test).
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/carve/voxel_grid.h"
#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/rig.h"

namespace voxmocap {

// What a sensor says about a voxel when it cannot test it.
enum class CarvePolicy : int {
  kKeep = 0,   // the sensor abstains; the other sensors decide
  kCarve = 1,  // the sensor removes the voxel
};

struct CarveConfig {
  // Voxel behind the camera or projecting outside the image. Keep: a body part outside one
  // sensor's view is not removed by that sensor.
  CarvePolicy outside_image = CarvePolicy::kKeep;
  // Pixel with no depth reading (0): structured light loses edges and dark surfaces, so a
  // hole is no evidence of free space. (Pixels labelled kNoSurfaceLabel by segmentation,
  // where nothing was ever in range, carve whatever this says.)
  CarvePolicy no_reading = CarvePolicy::kKeep;
  // Pixel of another person nearer than the voxel: the voxel is hidden, not absent.
  CarvePolicy occluded = CarvePolicy::kKeep;
  // Free-space tolerance: a voxel is carved when it lies more than
  // free_space_tolerance_m + free_space_tolerance_per_m2 * depth^2 in front of the measured
  // depth (the second term follows the sensor's z^2 noise).
  double free_space_tolerance_m = 0.02;
  double free_space_tolerance_per_m2 = 0.003;
  // 0 = every core.
  int num_threads = 0;

  void Validate() const;
};

// One sensor's images for one frame set: depth (mm) and the segmentation labels
// (0 = background, k = person k). Views: the caller keeps the pixels alive.
struct SensorImages {
  DepthView depth;
  LabelView labels;
};

struct CarveResult {
  GridSpec grid;
  std::vector<uint8_t> occupancy;  // grid.NumVoxels() bytes, 1 = occupied, layout of GridSpec::Linear
  std::vector<int32_t> indices;    // occupied voxels as (ix, iy, iz) triples, in linear order
  int64_t NumOccupied() const { return static_cast<int64_t>(indices.size() / 3); }
};

// World centres of the occupied voxels as float (x, y, z) triples, in the order of indices:
// the points that mean shift runs on.
std::vector<float> OccupiedCentres(const CarveResult& carved);

// The fast carver: blocks of voxels that one sensor sees entirely on background are
// removed at once (an integral image of "certainly carving" pixels), the rest voxel by
// voxel; blocks are shared between the cores. Agrees with CarveReference voxel for voxel.
CarveResult Carve(const Rig& rig, const std::vector<SensorImages>& images, int person,
                  const GridSpec& grid, const CarveConfig& config = {});

// The plain, slow carver that Carve is tested against: every voxel, every sensor.
CarveResult CarveReference(const Rig& rig, const std::vector<SensorImages>& images, int person,
                           const GridSpec& grid, const CarveConfig& config = {});

// One grid per person 1..num_persons: each around that person's fused foreground points,
// padded by padding_m, then carved. A person that no sensor sees gets an empty result.
std::vector<CarveResult> CarvePersons(const Rig& rig, const std::vector<SensorImages>& images,
                                      int num_persons, double voxel_size_m, double padding_m,
                                      const CarveConfig& config = {});

namespace carve_detail {

// Shared by both carvers, so that what a pixel says about a voxel has one definition.
inline Eigen::Vector3d ToCamera(const Eigen::Matrix<double, 3, 4>& m, const Eigen::Vector3d& p) {
  return {m(0, 0) * p.x() + m(0, 1) * p.y() + m(0, 2) * p.z() + m(0, 3),
          m(1, 0) * p.x() + m(1, 1) * p.y() + m(1, 2) * p.z() + m(1, 3),
          m(2, 0) * p.x() + m(2, 1) * p.y() + m(2, 2) * p.z() + m(2, 3)};
}

// The camera-frame centre of voxel (ix, iy, iz), by linearity: centre(0,0,0) plus steps
// along the grid axes. Both carvers evaluate exactly this expression, in this order, so
// they agree to the last bit; the fast one reuses Column() along a run of z.
struct VoxelToCamera {
  Eigen::Vector3d first, step_x, step_y, step_z;

  VoxelToCamera(const Eigen::Matrix<double, 3, 4>& camera_from_world, const GridSpec& grid)
      : first(ToCamera(camera_from_world, grid.Centre(0, 0, 0))),
        step_x(camera_from_world.col(0) * grid.voxel_size_m),
        step_y(camera_from_world.col(1) * grid.voxel_size_m),
        step_z(camera_from_world.col(2) * grid.voxel_size_m) {}

  Eigen::Vector3d Column(int ix, int iy) const {
    return {first.x() + ix * step_x.x() + iy * step_y.x(), first.y() + ix * step_x.y() + iy * step_y.y(),
            first.z() + ix * step_x.z() + iy * step_y.z()};
  }
  static Eigen::Vector3d Along(const Eigen::Vector3d& column, const Eigen::Vector3d& step_z, int iz) {
    return {column.x() + iz * step_z.x(), column.y() + iz * step_z.y(), column.z() + iz * step_z.z()};
  }
  Eigen::Vector3d At(int ix, int iy, int iz) const { return Along(Column(ix, iy), step_z, iz); }
};

inline double FreeSpaceTolerance(const CarveConfig& c, double depth_m) {
  return c.free_space_tolerance_m + c.free_space_tolerance_per_m2 * depth_m * depth_m;
}

// Whether a sensor removes a voxel at camera depth z_m that projects on pixel (col, row),
// inside the image.
inline bool PixelCarves(const CarveConfig& c, const SensorImages& im, int person, double z_m,
                        int col, int row) {
  const uint16_t d = im.depth.at(col, row);
  const uint8_t label = im.labels.at(col, row);
  if (d == 0) return label == kNoSurfaceLabel || c.no_reading == CarvePolicy::kCarve;
  if (label == 0) return true;  // silhouette test: background seen through this voxel
  const double depth_m = d * 1e-3;
  const bool in_free_space = z_m < depth_m - FreeSpaceTolerance(c, depth_m);
  if (label == person) return in_free_space;
  // Another person's pixel: the ray reached that person past this voxel (free space), or
  // that person stands in front of the voxel and hides it.
  return in_free_space || c.occluded == CarvePolicy::kCarve;
}

void CheckInputs(const Rig& rig, const std::vector<SensorImages>& images, int person,
                 const GridSpec& grid, const CarveConfig& config);

}  // namespace carve_detail

}  // namespace voxmocap
