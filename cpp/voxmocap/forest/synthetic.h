// Synthetic voxel scenes with known labels, for the forest's tests and benchmark.
//
// The box scene is the known-answer problem: axis-aligned boxes of random size, each voxel
// labelled by where it lies in its box (top layers, bottom layers, the low-x face, inside),
// a rule that a few occupancy probes above, below and beside a voxel decide.
// The body scene is body-like: a solid stand-in (head, torso, two jointed arms, two
// jointed legs, random proportions and limb angles, facing +x) with one label a limb segment,
// so that left and right, upper and lower limbs must be told apart.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace voxmocap::forest {

struct SyntheticScene {
  Eigen::Vector3i size_vox = Eigen::Vector3i::Zero();
  std::vector<uint8_t> occupancy;  // (nx, ny, nz), 1 = occupied
  std::vector<int32_t> indices;    // every occupied voxel, (ix, iy, iz), in linear order
  std::vector<uint8_t> labels;     // its label
  int64_t NumOccupied() const { return static_cast<int64_t>(labels.size()); }
};

// Labels 1 = top (the 4 highest layers of a box), 2 = bottom (4 lowest), 3 = the 3 layers
// of the low-x face, 4 = the rest. Two boxes in a 64 x 40 x 48 grid.
constexpr int kBoxSceneClasses = 5;
SyntheticScene MakeBoxScene(uint64_t seed);

// Labels 1 head, 2 upper torso, 3 lower torso, 4/5 right upper arm/forearm, 6/7 left upper
// arm/forearm, 8/9 right thigh/shin, 10/11 left thigh/shin; about 70,000-90,000 voxels in a
// 70 x 90 x 200 grid.
constexpr int kBodySceneClasses = 12;
SyntheticScene MakeBodyScene(uint64_t seed);

}  // namespace voxmocap::forest
