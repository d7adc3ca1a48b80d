// The volume hidden behind every view. Carving keeps whatever no sensor sees as free space,
// so behind a person seen from two sides a wedge survives that no sensor saw at all (with two
// sensors at 90 degrees, about as large as the body in front of it), and the forest and mean
// shift take it for arms and legs. A body part lies within a limb's or a trunk's thickness
// behind the surface some sensor measures in front of it; what lies deeper behind every
// sensor's surface is not body.
#pragma once

#include <vector>

#include "voxmocap/carve/carver.h"
#include "voxmocap/core/rig.h"

namespace voxmocap {

// Keeps the voxels of `carved` (carved on these images) that some sensor sees at most
// max_behind_m behind a measured depth on the pixel they project on (camera depth, any
// label); the others, and those no sensor has a reading for, are removed from the occupancy
// and the indices (still in linear order). `threads`: 0 = every core.
void RemoveHiddenVolume(const Rig& rig, const std::vector<SensorImages>& images, double max_behind_m, int threads,
                        CarveResult* carved);

}  // namespace voxmocap
