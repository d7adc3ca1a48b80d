// The empty scene each sensor sees, which segmentation subtracts: learnt from frame sets of
// the room without anyone in it (the first seconds of a capture, or a recording made
// before), or read from a dataset folder's background/ frames. One background a rig
// sensor, in rig order, in millimetres (0 = unknown), as SkeletonPipeline takes them.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "voxmocap/capture/source.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::live {

using Backgrounds = std::vector<std::vector<uint16_t>>;

// A pixel is known when it read in at least this share of the frames.
constexpr double kBackgroundValidFraction = 0.5;

// The background/ frames of the dataset at `folder` for the sensors of `rig` (matched by
// name). Throws std::invalid_argument when the dataset has none or lacks a rig sensor,
// std::runtime_error for an unreadable frame (naming the file).
Backgrounds BackgroundsOfDataset(const std::string& folder, const Rig& rig);

// The first `frame_sets` complete frame sets of `source` (at most
// BackgroundModel::kMaxFrames), for the sensors of `rig` matched by name to the source's.
// Throws std::runtime_error when the source ends, or `stop` says so, before enough came.
Backgrounds LearnBackgrounds(capture::Source& source, const Rig& rig, int frame_sets,
                             const std::function<bool()>& stop);

}  // namespace voxmocap::live
