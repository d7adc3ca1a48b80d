// The world frame of a calibration: the floor plane of the empty room (sample consensus of
// PCL's plane model restricted to planes facing the given "up", then a weighted total
// least-squares refinement) fixes Z up and height 0; x follows the reference sensor's view
// projected on the floor; the origin lies under the centre of the capture volume.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/intrinsics.h"

namespace voxmocap {

struct FloorConfig {
  // Only planes whose normal lies within this angle of the up hint are candidates.
  double max_tilt_deg = 30.0;
  // Inliers: within threshold_m + threshold_per_m2 * z^2 of the plane (z: the point's depth
  // in its own sensor), for sample consensus and for the refinement.
  double threshold_m = 0.01;
  double threshold_per_m2 = 0.006;
  int ransac_iterations = 1000;
  // Points taken from a background image: every pixel_stride-th pixel along rows and columns.
  int pixel_stride = 4;
  int min_inliers = 500;
  void Validate() const;
};

// Points of a depth image mapped by `frame_from_camera` (4x4), with the depth of each in
// its own camera (the noise model). Every `stride`-th pixel along rows and columns.
void BackProjectSubsampled(const Intrinsics& k, const DepthView& depth, const Eigen::Matrix4d& frame_from_camera,
                           int stride, std::vector<Eigen::Vector3d>* points, std::vector<double>* depths_m);

struct FloorPlane {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, towards the up hint
  double offset_m = 0;                                 // normal . p + offset_m = 0 on the plane
  int num_inliers = 0;
  double rms_m = 0;  // of the inliers' distances
};

// The floor among `points` (one frame, e.g. the reference camera's), whose normal is near
// `up_hint`. Throws std::invalid_argument when no such plane has min_inliers points.
FloorPlane FitFloorPlane(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& depths_m,
                         const Eigen::Vector3d& up_hint, const FloorConfig& config);

// world_from_frame: Z = the floor's normal, the floor at height 0, x = `forward` (a
// direction in the frame, e.g. the reference camera's optical axis) projected on the floor,
// the origin at `centre` (a point in the frame) projected on the floor.
Eigen::Matrix4d WorldFromFloor(const FloorPlane& floor, const Eigen::Vector3d& forward, const Eigen::Vector3d& centre);

}  // namespace voxmocap
