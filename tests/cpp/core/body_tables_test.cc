#include "voxmocap/core/body_model_tables.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace voxmocap {
namespace {

TEST(BodyTables, JointsAreThePapersThirteenInOrder) {
  EXPECT_EQ(kNumJoints, 13);
  EXPECT_STREQ(kJointNames[kHead], "head");
  EXPECT_STREQ(kJointNames[kRWrist], "r_wrist");
  EXPECT_STREQ(kJointNames[kLShoulder], "l_shoulder");
  EXPECT_STREQ(kJointNames[kLFoot], "l_foot");
}

TEST(BodyTables, EveryJointIsFedByItsOwnPartAndAnchorsAreValid) {
  std::set<std::string> names;
  int feeding[kNumJoints] = {};
  for (int i = 0; i < kNumParts; ++i) {
    const BodyPart& p = kBodyParts[i];
    EXPECT_TRUE(names.insert(p.name).second) << "duplicate part " << p.name;
    if (p.feeds_joint >= 0) {
      ASSERT_LT(p.feeds_joint, kNumJoints);
      ++feeding[p.feeds_joint];
      EXPECT_EQ(p.feeds_joint + 1, i) << "part j + 1 feeds joint j";
      EXPECT_STREQ(p.name, kJointNames[p.feeds_joint]);
    }
    for (const SkeletonPoint& q : {p.anchor_from, p.anchor_to}) {
      EXPECT_GE(q.a, 0);
      EXPECT_LT(q.a, kNumJoints);
      EXPECT_GE(q.b, 0);
      EXPECT_LT(q.b, kNumJoints);
      EXPECT_GE(q.t, 0.0);
      EXPECT_LE(q.t, 1.0);
    }
  }
  for (int j = 0; j < kNumJoints; ++j) EXPECT_EQ(feeding[j], 1) << kJointNames[j];
  EXPECT_STREQ(kBodyParts[kBackgroundPart].name, "background");
  // The supernumerary parts (paper, VI.A): neck, 4 torso quadrants, 8 limb segments.
  EXPECT_EQ(kNumParts, 1 + 13 + 1 + 4 + 8);
}

}  // namespace
}  // namespace voxmocap
