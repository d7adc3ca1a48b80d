// One frame set's skeletons as a line of the skeleton stream (JSON Lines), the format that
// python/voxmocap/export/stream.py defines and every exporter reads:
//
//   {"timestamp_us":33333,"frame":1,"sensors":["xtion1","xtion2"],"missing_sensors":["xtion3"],
//    "persons":[{"id":1,"joints":{"head":[0.01,-0.02,1.62],...,"l_foot":null},
//                "confidence":{"head":0.93,...,"l_foot":0.0}}]}
//
// Positions in world metres to the micrometre, confidences to 4 digits, a joint not found
// null with confidence 0. missing_sensors names the rig's sensors that had no frame in the
// set (lost or late): skeletons from fewer views than the rig has.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "voxmocap/pipeline/skeleton_pipeline.h"

namespace voxmocap::live {

struct SkeletonLineHeader {
  int64_t timestamp_us = 0;
  int64_t frame = 0;
  std::vector<std::string> sensors;          // present
  std::vector<std::string> missing_sensors;  // absent
};

// The line, ending in '\n'.
std::string SkeletonLine(const SkeletonLineHeader& header, const std::vector<PersonSkeleton>& persons);

}  // namespace voxmocap::live
