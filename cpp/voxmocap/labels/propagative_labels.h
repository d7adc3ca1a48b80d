// Ground-truth body-part labels of carved voxels, the paper's propagative way (section V):
// each part is seeded on its skeleton anchor (a joint, or the middle of a bone) and labels
// grow through connected occupied voxels (26-neighbourhood), so that every voxel takes the
// part whose seed is nearest *along the body*, never through the air: a torso voxel next
// to a hand stays torso. Needs only the joints, so it works on real MoCap data too.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/carve/carver.h"
#include "voxmocap/core/body_model_tables.h"

namespace voxmocap {

struct PropagationConfig {
  // A part whose anchor crosses no occupied voxel is seeded at the occupied voxel nearest
  // its anchor, if one lies within this distance; otherwise the part is absent.
  double max_seed_distance_m = 0.06;
};

struct PropagatedLabels {
  std::vector<uint8_t> parts;       // per occupied voxel (CarveResult::indices order); 0 = unreached
  std::vector<float> distance_m;    // geodesic distance to the seed that won
  std::array<int, kNumParts> seeds_per_part{};  // seed voxels per part (0 = part absent)
};

// joints_m: the 13 joints in world metres, NaN for a missing joint (parts that need it get
// no seed). Throws std::invalid_argument on a malformed carve result.
PropagatedLabels PropagateLabels(const CarveResult& carved, const std::array<Eigen::Vector3d, kNumJoints>& joints_m,
                                 const PropagationConfig& config = {});

// The world point of a skeleton point (NaN when a joint it needs is missing).
Eigen::Vector3d SkeletonPointWorld(const SkeletonPoint& p, const std::array<Eigen::Vector3d, kNumJoints>& joints_m);

}  // namespace voxmocap
