#pragma once

#include <array>
#include <vector>

#include "voxmocap/core/body_model_tables.h"
#include "voxmocap/joints/mean_shift.h"

namespace voxmocap {

// A person's legs kept apart from one frame set to the next. The forest tells left from
// right by where a part lies on the turned body, so a leg raised across or out to the side
// (a side kick with the trunk leaning away) can take the other leg's labels for a few frame
// sets, and rule 2 of limb_repair.h then keeps the wrong knee with its foot: both legs come
// out traded. Legs do not trade places within a fraction of a second, so when the knees and
// feet, traded, lie far nearer the same person's in the frame set before than as labelled,
// they are traded back. The arms are left alone: they cross in front of the body and swing
// fast enough that the frame before often says the wrong thing about them.
struct LegContinuityConfig {
  // Traded when the traded knees' and feet's summed distance from the earlier ones is under
  // this share of the labelled ones'; 0 = never.
  double swap_ratio = 0.2;
  // A person's earlier skeleton is the one whose hips' midpoint lies nearest, within this.
  double match_radius_m = 0.4;
  void Validate() const;  // std::invalid_argument naming the field
};

using SkeletonJoints = std::array<JointEstimate, kNumJoints>;

// Whether `now`'s legs are to be traded to follow `earlier` (the same person a frame set
// before): only with both knees and both feet found in both.
bool LegsTraded(const SkeletonJoints& earlier, const SkeletonJoints& now, double swap_ratio);

// The right knee and foot exchanged with the left ones (positions, confidences, all).
void TradeLegs(SkeletonJoints* joints);

// Each skeleton of `now` that follows one of `earlier` (hips' midpoints within
// config.match_radius_m; its hips found in both) has its legs traded where LegsTraded says.
// Returns, per skeleton of `now`, whether it was traded.
std::vector<bool> FollowEarlierLegs(const std::vector<SkeletonJoints>& earlier, std::vector<SkeletonJoints*>* now,
                                    const LegContinuityConfig& config);

}  // namespace voxmocap
