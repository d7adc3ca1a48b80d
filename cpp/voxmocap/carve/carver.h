// Voxel carving (paper, section IV.A): a voxel of person k survives only if every sensor
// that sees it agrees: it projects on a pixel of person k (silhouette test) and is not in
// front of that pixel's measured depth by more than a tolerance (free-space test).
#pragma once

#include <algorithm>
#include <cmath>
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
  // Background pixel whose surface (furniture, a wall) lies in front of the voxel: the sensor
  // cannot see the voxel. Keep: the voxel stays if at least behind_scene_min_views sensors
  // see it on this person (a foot behind a table for one sensor, in plain view of two
  // others), and goes otherwise (the inside of the furniture; the furniture behind the person
  // from one sensor). Carve: the plain silhouette test, which removes whatever any sensor's
  // scenery hides (in the demo's furnished room, even perfect labels missed the left foot on
  // 31 of 117 held-out frames and the right on 21, mostly because no voxel was left within
  // 6 cm of it: one sensor saw furniture in front of it).
  CarvePolicy behind_scene = CarvePolicy::kKeep;
  int behind_scene_min_views = 2;
  // Voxels whose centre lies below this height (world z; DESIGN: the floor is z = 0) are
  // removed: nothing sees under the floor, so the rule above would keep them under the feet.
  double floor_z_m = 0.0;
  // Free-space tolerance: a voxel is carved when it lies more than
  // free_space_tolerance_m + free_space_tolerance_per_m2 * depth^2 in front of the measured
  // depth (the second term follows the sensor's z^2 noise).
  double free_space_tolerance_m = 0.02;
  double free_space_tolerance_per_m2 = 0.003;
  // CarvePersons keeps a voxel only where some sensor measures a surface at most this far in
  // front of it (camera depth): voxels that every sensor sees only from behind a deeper
  // surface are the volume hidden behind all the views (with two sensors, a wedge as large as
  // the body behind it), not body (hidden_volume.h). 0: every voxel the carving keeps.
  double max_behind_surface_m = 0.2;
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

// The nonzero voxels of an occupancy grid of size n (GridSpec::Linear layout) as
// (ix, iy, iz) triples in linear order, x slabs shared between `threads` cores (0 = all).
std::vector<int32_t> OccupiedIndices(const std::vector<uint8_t>& occupancy, const Eigen::Vector3i& n, int threads = 0);

// Appends the occupied voxels of one z column (nz bytes at `column`, of grid column ix, iy)
// as triples at `out`, in z order; returns the end. Eight bytes are tested at once and only
// the set bytes of a nonzero word are visited, so a mostly empty column costs little.
int32_t* AppendOccupiedOfColumn(const uint8_t* column, int nz, int ix, int iy, int32_t* out);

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
// padded by padding_m, then carved, and what lies deeper than config.max_behind_surface_m
// behind every sensor's surface removed. A person that no sensor sees gets an empty result.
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

// Image position of camera point p under the pinhole model: the same expression as
// Intrinsics::Project without distortion, which the voxel tests, the block corners, the
// windows and the hidden volume all use, so that they agree to the last bit.
inline Eigen::Vector2d PinholeUv(const Intrinsics& k, const Eigen::Vector3d& p) {
  return {k.fx * (p.x() / p.z()) + k.cx, k.fy * (p.y() / p.z()) + k.cy};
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

// What one sensor says of a voxel at camera depth z_m that projects on pixel (col, row),
// inside the image. A voxel is removed when a sensor carves it, or when a sensor's scenery
// hides it and too few sensors see it on the person (VoxelCarved). Votes are summed: the
// flags are bits, the sensors that see the voxel on the person count from bit 2 up.
enum class PixelVote : uint32_t {
  kAbstain = 0,
  kCarves = 1,         // free space (or a policy that carves)
  kHiddenByScene = 2,  // background in front of the voxel, behind_scene = kKeep
  kSeenOnPerson = 4,   // this person's pixel, the voxel at or behind its surface (one count)
};

inline PixelVote PixelVoteOf(const CarveConfig& c, const SensorImages& im, int person, double z_m, int col,
                             int row) {
  const uint16_t d = im.depth.at(col, row);
  const uint8_t label = im.labels.at(col, row);
  if (d == 0) {
    return label == kNoSurfaceLabel || c.no_reading == CarvePolicy::kCarve ? PixelVote::kCarves : PixelVote::kAbstain;
  }
  const double depth_m = d * 1e-3;
  const bool in_free_space = z_m < depth_m - FreeSpaceTolerance(c, depth_m);
  if (label == 0) {
    // Background seen through this voxel, or scenery in front of it.
    if (in_free_space || c.behind_scene == CarvePolicy::kCarve) return PixelVote::kCarves;
    return PixelVote::kHiddenByScene;
  }
  if (label == person) return in_free_space ? PixelVote::kCarves : PixelVote::kSeenOnPerson;
  // Another person's pixel: the ray reached that person past this voxel (free space), or
  // that person stands in front of the voxel and hides it.
  return in_free_space || c.occluded == CarvePolicy::kCarve ? PixelVote::kCarves : PixelVote::kAbstain;
}

// Adds one sensor's vote to a voxel's tally.
inline void AddVote(unsigned* votes, PixelVote v) {
  if (v == PixelVote::kSeenOnPerson) {
    *votes += 4;
  } else {
    *votes |= static_cast<unsigned>(v);
  }
}

// The tally of every sensor's vote decides.
inline bool VoxelCarved(const CarveConfig& c, unsigned votes) {
  if (votes & static_cast<unsigned>(PixelVote::kCarves)) return true;
  return (votes & static_cast<unsigned>(PixelVote::kHiddenByScene)) &&
         static_cast<int>(votes >> 2) < c.behind_scene_min_views;
}

// The first z layer of a grid at or above the floor (voxel centres below it are removed).
inline int FirstLayerAboveFloor(const CarveConfig& c, const GridSpec& g) {
  const double layers = std::ceil((c.floor_z_m - g.origin_m.z()) / g.voxel_size_m - 0.5);
  return static_cast<int>(std::clamp(layers, 0.0, static_cast<double>(g.size_vox.z())));
}

void CheckInputs(const Rig& rig, const std::vector<SensorImages>& images, int person,
                 const GridSpec& grid, const CarveConfig& config);

}  // namespace carve_detail

}  // namespace voxmocap
