// A dataset folder as a source of frame sets, read through the same queues and
// synchroniser as devices: each sensor's frames in order with timestamps.csv's times.
#pragma once

#include <memory>
#include <string>

#include "voxmocap/capture/source.h"

namespace voxmocap::capture {

// Plays sequence `sequence` (empty: the first) of the dataset at `folder`. Its readers wait
// for room in their queues (options.drop_oldest is ignored): a folder is read as fast as
// the frame sets are consumed, and nothing is dropped.
std::unique_ptr<Source> OpenDataset(const std::string& folder, const std::string& sequence = "",
                                    const SourceOptions& options = {});

}  // namespace voxmocap::capture
