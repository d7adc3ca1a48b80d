#include "voxmocap/joints/leg_continuity.h"

#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "voxmocap/core/check.h"

namespace voxmocap {

namespace {

constexpr std::array<int, 2> kRightLeg = {kRKnee, kRFoot};
constexpr std::array<int, 2> kLeftLeg = {kLKnee, kLFoot};

bool LegsFound(const SkeletonJoints& j) {
  for (int k : {kRKnee, kRFoot, kLKnee, kLFoot}) {
    if (!j[k].found || !j[k].position_m.allFinite()) return false;
  }
  return true;
}

std::optional<Eigen::Vector3d> HipsMidpoint(const SkeletonJoints& j) {
  const JointEstimate &r = j[kRHip], &l = j[kLHip];
  if (!r.found || !l.found || !r.position_m.allFinite() || !l.position_m.allFinite()) return std::nullopt;
  return 0.5 * (r.position_m + l.position_m);
}

}  // namespace

void LegContinuityConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(swap_ratio) && swap_ratio >= 0 && swap_ratio < 1,
                 "leg_continuity.swap_ratio: must be in [0, 1), got " << swap_ratio);
  VOXMOCAP_CHECK(std::isfinite(match_radius_m) && match_radius_m > 0,
                 "leg_continuity.match_radius_m: must be > 0, got " << match_radius_m);
}

bool LegsTraded(const SkeletonJoints& earlier, const SkeletonJoints& now, double swap_ratio) {
  if (swap_ratio <= 0 || !LegsFound(earlier) || !LegsFound(now)) return false;
  double as_labelled = 0, traded = 0;
  for (int i = 0; i < 2; ++i) {
    const int r = kRightLeg[i], l = kLeftLeg[i];
    as_labelled += (now[r].position_m - earlier[r].position_m).norm() + (now[l].position_m - earlier[l].position_m).norm();
    traded += (now[r].position_m - earlier[l].position_m).norm() + (now[l].position_m - earlier[r].position_m).norm();
  }
  return traded < swap_ratio * as_labelled;
}

void TradeLegs(SkeletonJoints* joints) {
  for (int i = 0; i < 2; ++i) std::swap((*joints)[kRightLeg[i]], (*joints)[kLeftLeg[i]]);
}

std::vector<bool> FollowEarlierLegs(const std::vector<SkeletonJoints>& earlier, std::vector<SkeletonJoints*>* now,
                                    const LegContinuityConfig& config) {
  config.Validate();
  std::vector<bool> traded(now->size(), false);
  if (config.swap_ratio <= 0) return traded;
  for (size_t p = 0; p < now->size(); ++p) {
    SkeletonJoints* joints = (*now)[p];
    const std::optional<Eigen::Vector3d> hips = HipsMidpoint(*joints);
    if (!hips) continue;
    const SkeletonJoints* match = nullptr;
    double best = config.match_radius_m;
    for (const SkeletonJoints& e : earlier) {
      const std::optional<Eigen::Vector3d> earlier_hips = HipsMidpoint(e);
      if (!earlier_hips) continue;
      const double d = (*earlier_hips - *hips).norm();
      if (d <= best) {
        best = d;
        match = &e;
      }
    }
    if (match && LegsTraded(*match, *joints, config.swap_ratio)) {
      TradeLegs(joints);
      traded[p] = true;
    }
  }
  return traded;
}

}  // namespace voxmocap
