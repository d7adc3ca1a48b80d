// What a joint's confidence means: mean shift's confidence (the share of the joint's cloud in
// its final window) is no probability; on held-out material it is under-confident (a 0.5 is
// right nine times in ten for some joints, seven for others). A calibration maps it, joint by
// joint, through a non-decreasing piecewise-linear curve fitted on held-out frames with true
// joints (python/voxmocap/tracking/confidence_calibration.py) to the share of such joints
// found within 10 cm of the truth.
#pragma once

#include <array>
#include <vector>

#include "voxmocap/core/body_model_tables.h"

namespace voxmocap {

struct ConfidenceCalibration {
  // Per joint, the knots of its curve: confidences (strictly increasing, in [0, 1]) and the
  // probabilities they map to (non-decreasing, in [0, 1]). A joint without knots keeps its
  // confidence as it is; outside the knots the curve holds its end values.
  std::array<std::vector<double>, kNumJoints> confidence;
  std::array<std::vector<double>, kNumJoints> probability;

  bool Empty() const;
  // The calibrated confidence of `joint` (its confidence unchanged without knots).
  double Apply(int joint, double raw) const;
  void Validate() const;  // std::invalid_argument naming the joint and what is wrong
};

}  // namespace voxmocap
