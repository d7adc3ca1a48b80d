// The pipeline settings a model file carries in its provenance: whether it was trained on
// turned people and how the turn's half is decided, the mean shift and limb repairs its
// joint corrections were fitted with, and the corrections themselves. Capture must run a
// model as it was fitted, so every caller (the live executable, the Python tracker) starts
// from these, not from the engine's defaults.
//
//   provenance key      form                                         absent
//   canonical_heading   bool                                          false
//   heading_sign        "feet" | "forest"                             "feet"
//   mean_shift          {start_radius_m, target_radius_m, ...}        the engine's default
//   limb_pairs          {enabled, min_separation_m, ...}              the engine's default
//   joint_offsets       {joint name: {constant_m: [x, y, z], pull_m,   none (turned models only)
//                        child_pull_m (absent: 0)}}, a pull a number
//                        (times the identity) or 3 rows of 3 numbers
//   confidence_calibration {joint name: {confidence: [...], probability: [...]}}  none (mean shift's share)
//
// Fields a settings object does not know are ignored (a newer trainer may add some).
#pragma once

#include "voxmocap/forest/forest.h"
#include "voxmocap/pipeline/skeleton_pipeline.h"

namespace voxmocap {

// The settings of `model`, on top of `base` (segmentation, carving, threads and whatever
// the model does not say). Throws std::invalid_argument naming the key for a malformed entry.
PipelineConfig PipelineConfigOfModel(const forest::Forest& model, PipelineConfig base = {});

}  // namespace voxmocap
