#include "voxmocap/joints/mean_shift.h"

#include <gtest/gtest.h>

#include <random>

namespace voxmocap {
namespace {

struct Cloud {
  std::vector<float> points, weights;
  void Add(const Eigen::Vector3d& centre, double sigma, int count, float weight, std::mt19937& rng) {
    std::normal_distribution<double> g(0.0, sigma);
    for (int i = 0; i < count; ++i) {
      for (int a = 0; a < 3; ++a) points.push_back(static_cast<float>(centre[a] + g(rng)));
      weights.push_back(weight);
    }
  }
  int64_t size() const { return static_cast<int64_t>(weights.size()); }
};

TEST(MeanShift, FindsTheModeOfAMixtureAndIgnoresAnOutlierCluster) {
  // Paper, Figure 5: the barycentre sits between the part and a far cluster of outliers;
  // the window leads back to the part, not to the middle.
  std::mt19937 rng(4);
  Cloud c;
  const Eigen::Vector3d part(0.3, -0.2, 1.1), outliers(0.65, -0.2, 1.1);
  c.Add(part, 0.03, 3000, 0.9f, rng);
  c.Add(outliers, 0.04, 1000, 0.6f, rng);
  const auto barycentre_error = [&] {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    double w = 0;
    for (int64_t i = 0; i < c.size(); ++i) {
      m += c.weights[i] * Eigen::Vector3d(c.points[3 * i], c.points[3 * i + 1], c.points[3 * i + 2]);
      w += c.weights[i];
    }
    return (m / w - part).norm();
  }();
  EXPECT_GT(barycentre_error, 0.05);
  const JointEstimate e = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), {});
  ASSERT_TRUE(e.found);
  EXPECT_LT((e.position_m - part).norm(), 0.01);
  EXPECT_GT(e.confidence, 0.5);
  EXPECT_NEAR(e.radius_m, 0.06, 1e-9);
}

TEST(MeanShift, FastEqualsReference) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 5; ++trial) {
    Cloud c;
    c.Add({0, 0, 1}, 0.05, 800, 0.7f, rng);
    c.Add({0.2 + 0.05 * trial, 0.1, 1.2}, 0.03, 500, 0.4f, rng);
    std::uniform_real_distribution<float> u(0, 1);
    for (auto& w : c.weights) w *= u(rng);
    const JointEstimate a = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), {});
    const JointEstimate b = MeanShiftModeReference(c.points.data(), c.weights.data(), c.size(), {});
    EXPECT_EQ(a.found, b.found);
    EXPECT_EQ(a.position_m, b.position_m);
    EXPECT_EQ(a.support, b.support);
    EXPECT_EQ(a.radius_m, b.radius_m);
  }
}

// A cell that stands for k voxels (cell_voxels) weighs what k voxels at its place weigh:
// the mode of the cloud with each cell written out k times, up to the sums' rounding. A
// cell whose voxel weight is under min_weight stays out however many voxels it holds, and
// one voxel a cell is the plain call to the bit.
TEST(MeanShift, ACellOfSeveralVoxelsWeighsAsThoseVoxels) {
  std::mt19937 rng(21);
  for (const double coarse_cell_m : {0.0, 0.03}) {
    MeanShiftConfig cfg;
    cfg.coarse_cell_m = coarse_cell_m;
    Cloud c;
    c.Add({0, 0, 1}, 0.04, 600, 0.8f, rng);
    c.Add({0.15, 0.05, 1.1}, 0.03, 300, 0.5f, rng);
    std::uniform_int_distribution<int> k(1, 12);
    std::uniform_real_distribution<float> u(0, 1);
    std::vector<float> voxels(c.weights.size());
    Cloud expanded;
    for (int64_t i = 0; i < c.size(); ++i) {
      c.weights[i] *= u(rng);
      if (i % 50 == 0) c.weights[i] = 0.5f * cfg.min_weight;  // out, whatever its voxels
      voxels[i] = static_cast<float>(k(rng));
      for (int copy = 0; copy < static_cast<int>(voxels[i]); ++copy) {
        expanded.points.insert(expanded.points.end(), &c.points[3 * i], &c.points[3 * i + 3]);
        expanded.weights.push_back(c.weights[i]);
      }
    }
    const JointEstimate cells = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), cfg, voxels.data());
    const JointEstimate written_out = MeanShiftMode(expanded.points.data(), expanded.weights.data(), expanded.size(), cfg);
    ASSERT_TRUE(cells.found && written_out.found) << coarse_cell_m;
    EXPECT_LT((cells.position_m - written_out.position_m).norm(), 1e-6) << coarse_cell_m;
    EXPECT_NEAR(cells.support, written_out.support, 1e-6 * written_out.support) << coarse_cell_m;
    EXPECT_EQ(cells.radius_m, written_out.radius_m) << coarse_cell_m;
    const std::vector<float> ones(c.weights.size(), 1.0f);
    const JointEstimate plain = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), cfg);
    const JointEstimate one_each = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), cfg, ones.data());
    EXPECT_EQ(plain.position_m, one_each.position_m);
    EXPECT_EQ(plain.support, one_each.support);
  }
}

// With pooling the fast version still equals the reference to the bit (the same cubes in
// the same order, the same sums), for windows that pool, windows that do not, and a cloud
// scattered so widely that the cubes are hashed rather than tabled.
TEST(MeanShift, FastEqualsReferenceWhenWindowsPool) {
  std::mt19937 rng(12);
  for (int trial = 0; trial < 6; ++trial) {
    Cloud c;
    c.Add({0, 0, 1}, 0.05, 1500, 0.7f, rng);
    c.Add({0.2 + 0.05 * trial, 0.1, 1.2}, 0.03, 800, 0.4f, rng);
    std::uniform_real_distribution<float> u(0, 1);
    for (auto& w : c.weights) w *= u(rng);
    if (trial == 5) c.Add({40, -30, 20}, 0.01, 3, 0.05f, rng);  // far away, light: hashed cubes
    MeanShiftConfig cfg;
    cfg.coarse_cell_m = trial % 2 == 0 ? 0.02 : 0.03;
    cfg.coarse_min_radius_m = trial < 3 ? 0.12 : 0.0;  // pooled down to the target, or not below 0.12
    const JointEstimate a = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), cfg);
    const JointEstimate b = MeanShiftModeReference(c.points.data(), c.weights.data(), c.size(), cfg);
    ASSERT_TRUE(a.found && b.found) << trial;
    EXPECT_EQ(a.position_m, b.position_m) << trial;
    EXPECT_EQ(a.support, b.support) << trial;
    EXPECT_EQ(a.radius_m, b.radius_m) << trial;
    // And lands within a few millimetres of the mode of the cells themselves.
    MeanShiftConfig plain = cfg;
    plain.coarse_cell_m = 0;
    const JointEstimate p = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), plain);
    EXPECT_LT((a.position_m - p.position_m).norm(), 0.005) << trial;
  }
}

// Pooled cells: per cube of the lattice its weighted centroid and summed weight, in the order
// of first appearance, unusable cells left out; the total weight and first moment kept.
TEST(MeanShift, PoolCellsKeepsEachCubesWeightAndCentroid) {
  const std::vector<float> points = {0.001f, 0.001f, 0.001f,  0.015f, 0.002f, 0.003f,  0.025f, 0.0f, 0.0f,
                                     0.011f, 0.019f, 0.0f,    -0.001f, 0.0f, 0.0f,     0.012f, 0.012f, 0.012f};
  const std::vector<float> weights = {1.0f, 0.5f, 2.0f, 0.01f, 1.0f, 0.0f};
  std::vector<double> xyz, w;
  PoolCells(points.data(), weights.data(), 6, 0.05f, 0.02, &xyz, &w);
  // Cubes: (0,0,0) holds cells 0 and 1; (1,0,0) cell 2; cell 3 is under min_weight; (-1,0,0) cell 4; cell 5 weighs 0.
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0], 1.5);
  EXPECT_NEAR(xyz[0], (1.0 * 0.001 + 0.5 * 0.015) / 1.5, 1e-9);
  EXPECT_NEAR(xyz[2], (1.0 * 0.001 + 0.5 * 0.003) / 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(w[1], 2.0);
  EXPECT_NEAR(xyz[3], 0.025, 1e-9);
  EXPECT_DOUBLE_EQ(w[2], 1.0);
  EXPECT_NEAR(xyz[6], -0.001, 1e-9);
  EXPECT_THROW(PoolCells(points.data(), weights.data(), 6, 0.05f, 0.0, &xyz, &w), std::invalid_argument);
  MeanShiftConfig bad;
  bad.coarse_cell_m = -0.01;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

TEST(MeanShift, StepsBackOnAHollowCloud) {
  // Points on a sphere shell (in antipodal pairs, so the centre is an exact fixed point):
  // shrinking the window into the empty inside lowers the density, so the window stops
  // short of the target, centred on the shell's centre.
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 1);
  Cloud c;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d d = 0.15 * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d centre(0.5, 0.5, 1.0);
    for (const Eigen::Vector3d& q : {Eigen::Vector3d(centre + d), Eigen::Vector3d(centre - d)}) {
      for (int a = 0; a < 3; ++a) c.points.push_back(static_cast<float>(q[a]));
      c.weights.push_back(1.0f);
    }
  }
  const JointEstimate e = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), {});
  ASSERT_TRUE(e.found);
  EXPECT_GT(e.radius_m, 0.12);
  EXPECT_LT((e.position_m - Eigen::Vector3d(0.5, 0.5, 1.0)).norm(), 0.03);
}

TEST(MeanShift, TooLittleSupportIsMissingNotGuessed) {
  std::mt19937 rng(3);
  Cloud c;
  c.Add({0, 0, 1}, 0.02, 10, 0.9f, rng);
  const JointEstimate e = MeanShiftMode(c.points.data(), c.weights.data(), c.size(), {});
  EXPECT_FALSE(e.found);
  EXPECT_TRUE(std::isnan(e.position_m.x()));
  const JointEstimate none = MeanShiftMode(nullptr, nullptr, 0, {});
  EXPECT_FALSE(none.found);
}

TEST(MeanShift, EstimateJointsUsesEachJointsOwnPart) {
  std::mt19937 rng(5);
  std::vector<float> points, posteriors;
  for (int j = 0; j < kNumJoints; ++j) {
    if (j == kLWrist) continue;  // the left wrist has left the grid: no cells vote for it
    const Eigen::Vector3d centre(0.1 * j, 0.05 * (j % 3), 1.0);
    std::normal_distribution<double> g(0, 0.02);
    for (int i = 0; i < 300; ++i) {
      for (int a = 0; a < 3; ++a) points.push_back(static_cast<float>(centre[a] + g(rng)));
      std::vector<float> post(kNumParts, 0.0f);
      post[j + 1] = 0.8f;
      post[14] = 0.2f;  // some weight on the neck, which feeds no joint
      posteriors.insert(posteriors.end(), post.begin(), post.end());
    }
  }
  const int64_t n = static_cast<int64_t>(points.size() / 3);
  const auto joints = EstimateJoints(points.data(), posteriors.data(), n, kNumParts);
  for (int j = 0; j < kNumJoints; ++j) {
    if (j == kLWrist) {
      EXPECT_FALSE(joints[j].found);
      continue;
    }
    ASSERT_TRUE(joints[j].found) << kJointNames[j];
    EXPECT_LT((joints[j].position_m - Eigen::Vector3d(0.1 * j, 0.05 * (j % 3), 1.0)).norm(), 0.01) << kJointNames[j];
  }
  EXPECT_THROW(EstimateJoints(points.data(), posteriors.data(), n, 5), std::invalid_argument);
}

TEST(MeanShift, JointsFromSomePartsEqualJointsFromAll) {
  // Posteriors spread over every part, and the same joints from the columns that feed joints.
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(0, 1);
  std::normal_distribution<double> g(0, 0.15);
  const int64_t n = 6000;
  std::vector<float> points, all, fed;
  std::vector<int> parts;
  for (int p = 0; p < kNumParts; ++p) {
    if (kBodyParts[p].feeds_joint >= 0) parts.push_back(p);
  }
  for (int64_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) points.push_back(static_cast<float>(g(rng) + (a == 2 ? 1.0 : 0.0)));
    std::vector<float> row(kNumParts);
    float sum = 0;
    for (float& v : row) sum += (v = u(rng) * u(rng) * u(rng));
    for (float& v : row) all.push_back(v / sum);
    for (int p : parts) fed.push_back(all[i * kNumParts + p]);
  }
  MeanShiftConfig c;
  c.min_support = 1.0;
  const auto a = EstimateJoints(points.data(), all.data(), n, kNumParts, c);
  const auto b = EstimateJointsFromParts(points.data(), fed.data(), n, parts, c);
  int found = 0;
  for (int j = 0; j < kNumJoints; ++j) {
    EXPECT_EQ(a[j].found, b[j].found);
    found += a[j].found;
    if (a[j].found) EXPECT_EQ(a[j].position_m, b[j].position_m) << kJointNames[j];
    EXPECT_EQ(a[j].support, b[j].support);
    EXPECT_EQ(a[j].confidence, b[j].confidence);
  }
  EXPECT_EQ(found, kNumJoints);
  EXPECT_THROW(EstimateJointsFromParts(points.data(), fed.data(), n, {3, 2}, c), std::invalid_argument);
  EXPECT_THROW(EstimateJointsFromParts(points.data(), fed.data(), n, {1, kNumParts}, c), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
