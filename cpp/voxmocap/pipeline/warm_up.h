// Warming a pipeline up before capture. The first frame sets through a fresh pipeline run at
// half speed or worse: the model's nodes and leaf rows are cold in the caches, every worker's
// scratch buffers are still to be allocated and faulted in, the OpenMP team is still to be
// started. Live capture at the sensors' pace then skips the first frame sets. Running the
// pipeline on a stand-in person first pays those costs before the first real frame set.
#pragma once

#include <cstdint>
#include <vector>

#include "voxmocap/core/rig.h"
#include "voxmocap/pipeline/skeleton_pipeline.h"

namespace voxmocap {

// The floor point nearest every sensor's optical axis (least squares), where a rig looks;
// 2.5 m along the first sensor's axis, on the floor, when the axes do not fix one (a single
// sensor, parallel axes).
Eigen::Vector2d WhereTheRigLooks(const Rig& rig);

// The empty scene with a stand-in person (legs, trunk, arms and head of analytic solids,
// 1.7 m tall) standing at WhereTheRigLooks: depth in mm, one image a sensor, each pixel the
// nearer of the person and the empty scene.
std::vector<std::vector<uint16_t>> StandInFrameSet(const Rig& rig,
                                                   const std::vector<std::vector<uint16_t>>& backgrounds_mm);

// Runs `pipeline` `times` times on the calling thread on `stand_in` (StandInFrameSet of the
// pipeline's rig and backgrounds, drawn once for every thread: drawing it costs about what
// a frame set does) and discards the results: what each thread that will process frame
// sets calls first.
void WarmUp(const SkeletonPipeline& pipeline, const std::vector<std::vector<uint16_t>>& stand_in, int times = 2);

}  // namespace voxmocap
