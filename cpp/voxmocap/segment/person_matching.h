// One frame set in, one label image per sensor out: 0 = background, k = person k, the
// same k in every sensor, and kNoSurfaceLabel (255) where nothing was ever in range.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/rig.h"
#include "voxmocap/segment/foreground.h"

namespace voxmocap {

struct Person {
  int id = 0;                                        // 1-based, the label in the images
  Eigen::Vector3d centroid_m = Eigen::Vector3d::Zero();  // pixel-weighted, over all sensors
  std::vector<int> pixels_per_sensor;
};

struct Segmentation {
  std::vector<std::vector<uint8_t>> labels;  // per sensor, row-major
  std::vector<int> widths, heights;          // per sensor, the label image size
  std::vector<Person> persons;               // ordered by centroid x, then y
};

// Segments every sensor's depth against its background and matches the pieces across
// sensors by their 3D centroids. Sensors are shared between the cores.
Segmentation SegmentFrameSet(const Rig& rig, const std::vector<DepthView>& depths,
                             const std::vector<DepthView>& backgrounds, const SegmentConfig& config = {});

}  // namespace voxmocap
