#include "voxmocap/joints/limb_repair.h"

#include <gtest/gtest.h>

#include <initializer_list>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>

namespace voxmocap {
namespace {

// Cells with full posteriors (N x kNumParts); what a cluster's parts leave goes to background.
struct Cells {
  std::vector<float> points, posteriors;
  std::mt19937 rng{17};
  void Add(const Eigen::Vector3d& centre, int count, std::initializer_list<std::pair<int, float>> parts) {
    std::normal_distribution<double> g(0.0, 0.03);
    for (int i = 0; i < count; ++i) {
      for (int a = 0; a < 3; ++a) points.push_back(static_cast<float>(centre[a] + g(rng)));
      std::vector<float> row(kNumParts, 0.0f);
      float rest = 1.0f;
      for (const auto& [part, p] : parts) {
        row[part] = p;
        rest -= p;
      }
      row[kBackgroundPart] = rest;
      posteriors.insert(posteriors.end(), row.begin(), row.end());
    }
  }
  int64_t size() const { return static_cast<int64_t>(points.size() / 3); }
  std::array<JointEstimate, kNumJoints> Joints(const LimbRepairConfig& pairs, const MeanShiftConfig& ms = {}) const {
    auto joints = EstimateJoints(points.data(), posteriors.data(), size(), kNumParts, ms);
    RepairLimbJoints(points.data(), posteriors.data(), size(), ms, pairs, &joints);
    return joints;
  }
};

const Eigen::Vector3d kHandOfBentArm(0.53, -0.18, 1.38);
constexpr int kRFootPart = kRFoot + 1, kLFootPart = kLFoot + 1, kRKneePart = kRKnee + 1, kLKneePart = kLKnee + 1;
const Eigen::Vector3d kFootA(0.15, 0.0, 0.05), kFootB(-0.15, 0.0, 0.05), kUp(0.0, 0.0, 0.45);

LimbRepairConfig Disabled() {
  LimbRepairConfig c;
  c.enabled = false;
  return c;
}

// Two feet 30 cm apart, both labelled more right than left: mean shift puts both feet on
// the denser one (what the demo's forest does to a quarter of its frames' feet).
Cells CollapsedFeet(int cells_on_b = 400) {
  Cells c;
  c.Add(kFootA, 600, {{kRFootPart, 0.6f}, {kLFootPart, 0.4f}});
  c.Add(kFootB, cells_on_b, {{kRFootPart, 0.6f}, {kLFootPart, 0.4f}});
  return c;
}

TEST(LimbRepair, CollapsedFeetAreSplitOntoBothFeet) {
  const Cells c = CollapsedFeet();
  const auto before = c.Joints(Disabled());
  ASSERT_TRUE(before[kRFoot].found && before[kLFoot].found);
  ASSERT_LT((before[kRFoot].position_m - kFootA).norm(), 0.03);  // the collapse this repairs
  ASSERT_LT((before[kLFoot].position_m - kFootA).norm(), 0.03);

  const auto after = c.Joints({});
  ASSERT_TRUE(after[kRFoot].found && after[kLFoot].found);
  // Without knees, each side takes the mode holding more of its own part: A is denser, so
  // its 0.6 share of right-foot weight outweighs what the swap would gather.
  EXPECT_LT((after[kRFoot].position_m - kFootA).norm(), 0.03);
  EXPECT_LT((after[kLFoot].position_m - kFootB).norm(), 0.03);
}

TEST(LimbRepair, FeetGoToTheKneesAboveThem) {
  Cells c = CollapsedFeet();
  // The right knee stands over B, the left over A: the shins are shortest with the right
  // foot on B, whatever the foot labels say.
  c.Add(kFootB + kUp, 400, {{kRKneePart, 0.9f}});
  c.Add(kFootA + kUp, 400, {{kLKneePart, 0.9f}});
  const auto after = c.Joints({});
  ASSERT_TRUE(after[kRFoot].found && after[kLFoot].found);
  EXPECT_LT((after[kRFoot].position_m - kFootB).norm(), 0.03);
  EXPECT_LT((after[kLFoot].position_m - kFootA).norm(), 0.03);
  EXPECT_LT((after[kRKnee].position_m - (kFootB + kUp)).norm(), 0.03);

  LimbRepairConfig no_chain;
  no_chain.feet_follow_knees = false;
  const auto split_only = c.Joints(no_chain);
  EXPECT_LT((split_only[kRFoot].position_m - kFootA).norm(), 0.03);
}

TEST(LimbRepair, ASecondModeTooWeakLeavesThePairAsItWas) {
  // 60 cells on B: a stray clump, under a fifth of A's support.
  const Cells c = CollapsedFeet(60);
  const auto before = c.Joints(Disabled());
  const auto after = c.Joints({});
  for (int j : {kRFoot, kLFoot}) {
    EXPECT_EQ(after[j].position_m, before[j].position_m);
    EXPECT_EQ(after[j].support, before[j].support);
  }
}

TEST(LimbRepair, DistinctLimbsAreLeftAlone) {
  Cells c;
  c.Add(kFootA, 500, {{kRFootPart, 0.9f}});
  c.Add(kFootB, 500, {{kLFootPart, 0.9f}});
  c.Add(kFootA + kUp, 400, {{kRKneePart, 0.9f}});
  c.Add(kFootB + kUp, 400, {{kLKneePart, 0.9f}});
  const auto before = c.Joints(Disabled());
  const auto after = c.Joints({});
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(after[j].found, before[j].found) << kJointNames[j];
    if (before[j].found) EXPECT_EQ(after[j].position_m, before[j].position_m) << kJointNames[j];
  }
}

TEST(LimbRepair, PartSubsetGivesTheFullPosteriorsResult) {
  Cells c = CollapsedFeet();
  c.Add(kFootB + kUp, 400, {{kRKneePart, 0.9f}});
  c.Add(kFootA + kUp, 400, {{kLKneePart, 0.9f}});
  std::vector<int> parts;
  for (int p = 1; p <= kNumJoints; ++p) parts.push_back(p);  // the parts that feed a joint
  std::vector<float> subset;
  for (int64_t i = 0; i < c.size(); ++i) {
    for (int p : parts) subset.push_back(c.posteriors[i * kNumParts + p]);
  }
  const MeanShiftConfig ms;
  auto joints = EstimateJointsFromParts(c.points.data(), subset.data(), c.size(), parts, ms);
  RepairLimbJoints(c.points.data(), subset.data(), c.size(), parts, ms, LimbRepairConfig{}, &joints);
  const auto full = c.Joints({}, ms);
  for (int j = 0; j < kNumJoints; ++j) {
    ASSERT_EQ(joints[j].found, full[j].found) << kJointNames[j];
    if (full[j].found) EXPECT_EQ(joints[j].position_m, full[j].position_m) << kJointNames[j];
  }
  EXPECT_TRUE(full[kRFoot].found && full[kLFoot].found && full[kRKnee].found);
}

// An arm held out in front (a punch): shoulder, elbow 28 cm ahead, the hand 25 cm further,
// and a denser clump of wrist-labelled cells on the thigh, where the forest confuses them.
Cells PunchingArm(bool with_elbow = true) {
  Cells c;
  const Eigen::Vector3d shoulder(0.0, -0.18, 1.40), elbow(0.28, -0.18, 1.38), hand(0.53, -0.18, 1.36);
  c.Add(shoulder, 300, {{kRShoulder + 1, 0.9f}});
  if (with_elbow) c.Add(elbow, 200, {{kRElbow + 1, 0.9f}});
  c.Add(hand, 150, {{kRWrist + 1, 0.7f}});
  c.Add(Eigen::Vector3d(0.05, -0.12, 0.80), 400, {{kRWrist + 1, 0.4f}});  // the thigh
  return c;
}

TEST(LimbRepair, AWristIsSoughtWithinReachOfItsElbow) {
  const Eigen::Vector3d hand(0.53, -0.18, 1.36);
  const Cells c = PunchingArm();
  LimbRepairConfig off;
  off.wrist_reach_m = 0;
  const auto before = c.Joints(off);
  ASSERT_TRUE(before[kRWrist].found);
  ASSERT_GT((before[kRWrist].position_m - hand).norm(), 0.2);  // pulled to the thigh: what rule 3 repairs
  const auto after = c.Joints({});
  ASSERT_TRUE(after[kRWrist].found);
  EXPECT_LT((after[kRWrist].position_m - hand).norm(), 0.03);
  // The elbow and shoulder were where they belong already: rule 3 finds the same modes.
  EXPECT_LT((after[kRElbow].position_m - before[kRElbow].position_m).norm(), 1e-9);
  EXPECT_EQ(after[kRShoulder].position_m, before[kRShoulder].position_m);
}

// The repairs with the joints' kept cells give the same joints as those that gather the
// cells again from the posteriors, to the bit, on the punching arm and on noisy cells.
TEST(LimbRepair, KeptCellsGiveTheSameRepairsAsGatheringThemAgain) {
  std::vector<Cells> cases;
  cases.push_back(PunchingArm());
  Cells noisy = PunchingArm();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 0.8);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d p(u(rng), u(rng) - 0.2, 0.6 + u(rng));
    noisy.Add(p, 1, {{kRWrist + 1, static_cast<float>(0.3 * (u(rng) + 0.3))}, {kRElbow + 1, 0.2f}});
  }
  cases.push_back(noisy);
  std::vector<int> all(kNumParts);
  for (int p = 0; p < kNumParts; ++p) all[p] = p;
  const MeanShiftConfig ms;
  for (const Cells& c : cases) {
    const auto scanned = c.Joints({}, ms);
    JointCells cells;
    auto kept = EstimateJointsFromParts(c.points.data(), c.posteriors.data(), c.size(), all, ms, &cells);
    ASSERT_FALSE(cells.empty());
    RepairLimbJoints(c.points.data(), c.posteriors.data(), c.size(), all, ms, LimbRepairConfig{}, &kept, &cells);
    for (int j = 0; j < kNumJoints; ++j) {
      ASSERT_EQ(kept[j].found, scanned[j].found) << kJointNames[j];
      if (!scanned[j].found) continue;
      EXPECT_EQ(kept[j].position_m, scanned[j].position_m) << kJointNames[j];
      EXPECT_EQ(kept[j].support, scanned[j].support) << kJointNames[j];
    }
  }
  EXPECT_THROW(JointCells().ModeWithinReach(kNumJoints, Eigen::Vector3d::Zero(), 0.3), std::invalid_argument);
  EXPECT_FALSE(JointCells().ModeWithinReach(kRWrist, Eigen::Vector3d::Zero(), 0.3).found);
}

TEST(LimbRepair, AnArmJointWithNothingWithinReachKeepsItsMode) {
  // No elbow found: the wrist has nothing to be near, and keeps its first mode.
  const Cells c = PunchingArm(false);
  LimbRepairConfig off;
  off.wrist_reach_m = off.elbow_reach_m = 0;
  const auto before = c.Joints(off);
  const auto after = c.Joints({});
  ASSERT_FALSE(after[kRElbow].found);
  EXPECT_EQ(after[kRWrist].position_m, before[kRWrist].position_m);
  // A reach too short for any cell: the joint keeps its mode too.
  LimbRepairConfig tiny;
  tiny.wrist_reach_m = 0.001;
  const auto kept = PunchingArm().Joints(tiny);
  const auto first = PunchingArm().Joints(off);
  EXPECT_EQ(kept[kRWrist].position_m, first[kRWrist].position_m);
}

// A bent-in forearm as the forest labels it on unseen motion: wrist weight spread over the
// elbow (a dense clump) and along the forearm to the hand 25 cm from the elbow, where less of
// it is; mean shift's wrist lands on the elbow.
Cells WristDrawnOntoElbow() {
  Cells c;
  const Eigen::Vector3d shoulder(0.0, -0.18, 1.40), elbow(0.28, -0.18, 1.38);
  c.Add(shoulder, 300, {{kRShoulder + 1, 0.9f}});
  c.Add(elbow, 250, {{kRElbow + 1, 0.5f}, {kRWrist + 1, 0.4f}});
  for (int cm = 5; cm <= 25; cm += 2) {
    c.Add(elbow + Eigen::Vector3d(0.01 * cm, 0.0, 0.0), 12, {{kRWrist + 1, 0.5f}});
  }
  c.Add(kHandOfBentArm, 40, {{kRWrist + 1, 0.6f}});
  return c;
}

TEST(LimbRepair, AWristOnItsElbowMovesToTheForearmsFarEnd) {
  const Cells c = WristDrawnOntoElbow();
  LimbRepairConfig off;
  off.min_forearm_m = 0;
  const auto before = c.Joints(off);
  ASSERT_TRUE(before[kRWrist].found && before[kRElbow].found);
  ASSERT_LT((before[kRWrist].position_m - before[kRElbow].position_m).norm(), 0.10);
  const auto after = c.Joints({});
  ASSERT_TRUE(after[kRWrist].found);
  EXPECT_LT((after[kRWrist].position_m - kHandOfBentArm).norm(), 0.05);
  EXPECT_GT((after[kRWrist].position_m - after[kRElbow].position_m).norm(), 0.18);
  // Its confidence is its window's share of the wrist's weight, as mean shift's: lower than
  // the clump on the elbow held, and no more than 1.
  EXPECT_GT(after[kRWrist].confidence, 0.0);
  EXPECT_LT(after[kRWrist].confidence, before[kRWrist].confidence);
  EXPECT_EQ(after[kRElbow].position_m, before[kRElbow].position_m);
  // The other joints are not touched; neither is a wrist far enough from its elbow.
  for (int j = 0; j < kNumJoints; ++j) {
    if (j == kRWrist || !before[j].found) continue;
    EXPECT_EQ(after[j].position_m, before[j].position_m) << kJointNames[j];
  }
  const auto punch = PunchingArm().Joints({});
  const auto punch_off = PunchingArm().Joints(off);
  EXPECT_EQ(punch[kRWrist].position_m, punch_off[kRWrist].position_m);
  // No cell of enough wrist weight within reach: the wrist keeps its mode.
  LimbRepairConfig strict;
  strict.forearm_end_min_weight = 0.95;
  EXPECT_EQ(c.Joints(strict)[kRWrist].position_m, before[kRWrist].position_m);
}

TEST(LimbRepair, NoCellsAndMissingJointsAreNoError) {
  std::array<JointEstimate, kNumJoints> joints{};
  RepairLimbJoints(nullptr, nullptr, 0, MeanShiftConfig{}, LimbRepairConfig{}, &joints);
  for (const auto& j : joints) EXPECT_FALSE(j.found);
}

TEST(LimbRepair, ValidateNamesTheField) {
  // Each field spoilt alone: Validate refuses the config, naming that field.
  const struct {
    const char* field;
    void (*spoil)(LimbRepairConfig&);
  } cases[] = {
      {"min_second_share", [](LimbRepairConfig& c) { c.min_second_share = 1.5; }},
      {"suppression_radius_m", [](LimbRepairConfig& c) { c.suppression_radius_m = 0; }},
      {"wrist_reach_m", [](LimbRepairConfig& c) { c.wrist_reach_m = -1; }},
      {"min_forearm_m", [](LimbRepairConfig& c) { c.min_forearm_m = -0.1; }},
      {"forearm_end_quantile", [](LimbRepairConfig& c) { c.forearm_end_quantile = 1.5; }},
      {"forearm_end_min_weight", [](LimbRepairConfig& c) { c.forearm_end_min_weight = -0.2; }},
  };
  for (const auto& k : cases) {
    LimbRepairConfig c;
    k.spoil(c);
    try {
      c.Validate();
      ADD_FAILURE() << "accepted a bad " << k.field;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("limb_repair.") + k.field), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace voxmocap
