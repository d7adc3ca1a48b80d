#include "voxmocap/joints/leg_continuity.h"

#include <gtest/gtest.h>

#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace voxmocap {
namespace {

// A standing person at (x, y): hips 0.9 m up, the right leg on -x, knees 0.5 m, feet on the floor.
SkeletonJoints Standing(double x, double y) {
  struct Place {
    int joint;
    double dx, z;
  };
  constexpr Place kPlaces[] = {{kHead, 0, 1.6},      {kRShoulder, -0.18, 1.4}, {kLShoulder, 0.18, 1.4},
                               {kRElbow, -0.2, 1.1}, {kLElbow, 0.2, 1.1},      {kRWrist, -0.2, 0.85},
                               {kLWrist, 0.2, 0.85}, {kRHip, -0.1, 0.9},       {kLHip, 0.1, 0.9},
                               {kRKnee, -0.1, 0.5},  {kLKnee, 0.1, 0.5},       {kRFoot, -0.1, 0.05},
                               {kLFoot, 0.1, 0.05}};
  SkeletonJoints j;
  for (const Place& p : kPlaces) {
    j[p.joint].position_m = Eigen::Vector3d(x + p.dx, y, p.z);
    j[p.joint].found = true;
    j[p.joint].confidence = 0.5 + 0.01 * p.joint;
  }
  return j;
}

// The right leg raised sideways to hip height (a side kick), the left standing.
SkeletonJoints Kicking(double x, double y) {
  SkeletonJoints j = Standing(x, y);
  j[kRKnee].position_m = Eigen::Vector3d(x - 0.5, y, 0.95);
  j[kRFoot].position_m = Eigen::Vector3d(x - 0.9, y, 1.0);
  return j;
}

TEST(LegContinuity, TradesLegsThatSwappedSidesSinceTheFrameSetBefore) {
  const SkeletonJoints earlier = Kicking(0, 0);
  SkeletonJoints now = Kicking(0.02, 0);
  TradeLegs(&now);  // the forest gave the raised leg the left labels
  const double raised_confidence = now[kLKnee].confidence;
  EXPECT_TRUE(LegsTraded(earlier, now, 0.2));
  std::vector<SkeletonJoints*> people{&now};
  EXPECT_EQ(FollowEarlierLegs({earlier}, &people, LegContinuityConfig{}), std::vector<bool>{true});
  EXPECT_NEAR(now[kRFoot].position_m.x(), -0.88, 1e-12);
  EXPECT_NEAR(now[kLFoot].position_m.x(), 0.12, 1e-12);
  EXPECT_EQ(now[kRKnee].confidence, raised_confidence);  // a joint's estimate moves whole
  EXPECT_NEAR(now[kRHip].position_m.x(), -0.08, 1e-12);  // hips keep their labels
}

TEST(LegContinuity, KeepsLegsThatMovedOrAreNearlyEitherWay) {
  // A leg kicking out from standing is far from the earlier one either way round.
  EXPECT_FALSE(LegsTraded(Standing(0, 0), Kicking(0, 0), 0.2));
  // Legs side by side, as labelled: traded would be farther.
  EXPECT_FALSE(LegsTraded(Standing(0, 0), Standing(0.05, 0), 0.2));
  // Legs together (the traded pair not five times nearer): left alone.
  SkeletonJoints together = Standing(0, 0), now = Standing(0, 0);
  for (int j : {kRKnee, kRFoot, kLKnee, kLFoot}) together[j].position_m.x() = 0.02 * (j == kRKnee || j == kRFoot ? -1 : 1);
  for (int j : {kRKnee, kRFoot, kLKnee, kLFoot}) now[j].position_m.x() = -together[j].position_m.x() * 0.5;
  EXPECT_FALSE(LegsTraded(together, now, 0.2));
  // A ratio of 0 never trades.
  SkeletonJoints swapped = Kicking(0, 0);
  TradeLegs(&swapped);
  EXPECT_TRUE(LegsTraded(Kicking(0, 0), swapped, 0.2));
  EXPECT_FALSE(LegsTraded(Kicking(0, 0), swapped, 0.0));
}

TEST(LegContinuity, NeedsBothLegsInBothFrameSets) {
  SkeletonJoints now = Kicking(0, 0);
  TradeLegs(&now);
  SkeletonJoints earlier = Kicking(0, 0);
  earlier[kLFoot].found = false;
  EXPECT_FALSE(LegsTraded(earlier, now, 0.2));
  earlier = Kicking(0, 0);
  now[kRKnee].position_m.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(LegsTraded(earlier, now, 0.2));
}

TEST(LegContinuity, EachPersonFollowsTheNearestEarlierOne) {
  // Two people 1.5 m apart; only the second traded its legs, and each is matched to its own
  // earlier skeleton, not to the other person's.
  SkeletonJoints a = Kicking(0, 0), b = Kicking(1.5, 0);
  TradeLegs(&b);
  std::vector<SkeletonJoints*> people{&a, &b};
  EXPECT_EQ(FollowEarlierLegs({Kicking(1.52, 0), Kicking(0.01, 0)}, &people, LegContinuityConfig{}),
            (std::vector<bool>{false, true}));
  EXPECT_NEAR(b[kRFoot].position_m.x(), 0.6, 1e-12);
  // Someone who has no earlier skeleton within the radius decides alone.
  SkeletonJoints c = Kicking(3, 0);
  TradeLegs(&c);
  std::vector<SkeletonJoints*> newcomer{&c};
  EXPECT_EQ(FollowEarlierLegs({Kicking(0, 0)}, &newcomer, LegContinuityConfig{}), std::vector<bool>{false});
  // Without hips nothing matches.
  SkeletonJoints d = Kicking(0, 0);
  TradeLegs(&d);
  d[kRHip].found = false;
  std::vector<SkeletonJoints*> hipless{&d};
  EXPECT_EQ(FollowEarlierLegs({Kicking(0, 0)}, &hipless, LegContinuityConfig{}), std::vector<bool>{false});
}

TEST(LegContinuity, RefusesBadSettings) {
  for (double ratio : {-0.1, 1.0, std::numeric_limits<double>::quiet_NaN()}) {
    LegContinuityConfig c;
    c.swap_ratio = ratio;
    EXPECT_THROW(c.Validate(), std::invalid_argument);
  }
  LegContinuityConfig c;
  c.match_radius_m = 0;
  try {
    c.Validate();
    FAIL() << "a radius of 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("leg_continuity.match_radius_m"), std::string::npos);
  }
}

}  // namespace
}  // namespace voxmocap
