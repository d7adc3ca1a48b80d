#include "voxmocap/carve/heading.h"

#include <gtest/gtest.h>

#include <array>
#include <set>

#include <Eigen/Geometry>

#include "test_sizes.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap {
namespace {

// A crude standing body: legs, a wide shoulder bar at 65-80% height, a head; turned by yaw.
CarveResult Body(double yaw) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d c(0.3, -0.2, 0);
  const std::vector<Solid> solids = {
      Solid::Box(c + r * Eigen::Vector3d(0, 0, 0.45), {0.15, 0.08, 0.45}, r, 1),
      Solid::Box(c + r * Eigen::Vector3d(0, 0, 1.25), {0.25, 0.10, 0.15}, r, 1),
      Solid::Sphere(c + Eigen::Vector3d(0, 0, 1.6), 0.1, 1),
      // Feet reaching forward (towards -y before the turn, as a body facing -y).
      Solid::Box(c + r * Eigen::Vector3d(0, -0.12, 0.04), {0.14, 0.10, 0.04}, r, 1)};
  CarveResult out;
  out.grid = GridSpec{{-0.3, -0.8, 0.0}, {120, 120, 175}, 0.01};
  out.occupancy.assign(out.grid.NumVoxels(), 0);
  for (int x = 0; x < 120; ++x)
    for (int y = 0; y < 120; ++y)
      for (int z = 0; z < 175; ++z)
        for (const Solid& s : solids)
          if (s.Contains(out.grid.Centre(x, y, z))) {
            out.occupancy[out.grid.Linear(x, y, z)] = 1;
            out.indices.insert(out.indices.end(), {x, y, z});
            break;
          }
  return out;
}

// The occupied voxels of a carving by a plain scan of its occupancy, in linear order.
std::vector<int32_t> OccupiedInLinearOrder(const CarveResult& c) {
  std::vector<int32_t> occupied;
  const Eigen::Vector3i n = c.grid.size_vox;
  for (int x = 0; x < n.x(); ++x)
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z)
        if (c.occupancy[c.grid.Linear(x, y, z)]) occupied.insert(occupied.end(), {x, y, z});
  return occupied;
}

// Reduced: a turn the other way and one past a right angle (front told from back).
std::vector<double> Yaws(std::vector<double> full, std::vector<double> reduced) {
  return testing::ReducedTestSizes() ? reduced : full;
}

TEST(CanonicalPose, HeadingIsTheShoulderAxisAndTurningAlignsItWithX) {
  for (double yaw : Yaws({0.0, 0.4, 1.2, -0.9, 2.5}, {-0.9, 2.5})) {
    const CarveResult body = Body(yaw);
    const Heading h = EstimateHeading(body);
    // The full heading, front told from back by the feet.
    EXPECT_NEAR(std::remainder(h.yaw_rad - yaw, 2 * M_PI), 0.0, 0.03) << yaw;
    const CarveResult turned = TurnToHeading(body, h);
    EXPECT_NEAR(double(turned.NumOccupied()) / body.NumOccupied(), 1.0, 0.03);
    // Its indices are its occupied voxels, in linear order.
    EXPECT_EQ(turned.indices, OccupiedInLinearOrder(turned)) << yaw;
    EXPECT_NEAR(std::remainder(EstimateHeading(turned).yaw_rad, 2 * M_PI), 0.0, 0.03) << yaw;
    // A point and its round trip through the turned frame.
    const Eigen::Vector3d p(0.7, -0.1, 1.0);
    EXPECT_LT((FromTurned(ToTurned(p, h), h) - p).norm(), 1e-12);
  }
}

// The occupied voxels' centres in whole millimetres, to compare grids with different origins.
std::set<std::array<long, 3>> CentresMm(const CarveResult& c) {
  std::set<std::array<long, 3>> out;
  for (int64_t v = 0; v < c.NumOccupied(); ++v) {
    const Eigen::Vector3d p = c.grid.Centre(c.indices[3 * v], c.indices[3 * v + 1], c.indices[3 * v + 2]);
    out.insert({std::lround(1000 * p.x()), std::lround(1000 * p.y()), std::lround(1000 * p.z())});
  }
  return out;
}

// The mirrored half turn is the resampled one: the same voxels where they are, with its
// indices its occupied voxels in linear order; the pivot must be on the half-voxel lattice.
TEST(CanonicalPose, HalfTurnAboutAHalfVoxelPivotIsTheTurnByAHalfCircleMore) {
  for (double yaw : Yaws({0.0, 0.4, 1.2, -0.9, 2.5}, {-0.9, 2.5})) {
    const CarveResult body = Body(yaw);
    Heading h = EstimateHeading(body);
    h.pivot_m = PivotOnHalfVoxels(h.pivot_m, body.grid.voxel_size_m);
    EXPECT_LE((h.pivot_m - EstimateHeading(body).pivot_m).cwiseAbs().maxCoeff(), 0.0025 + 1e-12);
    const CarveResult turned = TurnToHeading(body, h);
    const CarveResult mirrored = HalfTurn(turned, h.pivot_m);
    Heading opposite = h;
    opposite.yaw_rad = std::remainder(h.yaw_rad + M_PI, 2 * M_PI);
    const CarveResult resampled = TurnToHeading(body, opposite);
    EXPECT_EQ(CentresMm(mirrored), CentresMm(resampled)) << yaw;
    EXPECT_EQ(mirrored.NumOccupied(), turned.NumOccupied());
    EXPECT_EQ(mirrored.indices, OccupiedInLinearOrder(mirrored)) << yaw;
  }
  const CarveResult body = Body(0.3);
  EXPECT_THROW(HalfTurn(body, Eigen::Vector2d(0.1234, 0.0)), std::invalid_argument);
}

// The body's estimated heading with its pivot on the half-voxel lattice, as the pipeline turns.
Heading LatticeHeading(const CarveResult& body) {
  Heading h = EstimateHeading(body);
  h.pivot_m = PivotOnHalfVoxels(h.pivot_m, body.grid.voxel_size_m);
  return h;
}

// Columns turned without listing their voxels give, from the columns alone, what the listed
// voxels give: the same sample at every step, the same position reference, the same list once
// listed and the same copy, for the turn and its half turn.
TEST(CanonicalPose, UnlistedTurnedColumnsSampleAndMeasureAsListed) {
  for (double yaw : Yaws({0.0, 0.4, 1.2, -0.9, 2.5}, {-0.9, 2.5})) {
    const CarveResult body = Body(yaw);
    const Heading h = LatticeHeading(body);
    const ColumnRuns runs = RunsOfColumns(body);
    for (double extra : {0.0, 0.7, -2.1}) {
      Heading turn = h;
      turn.yaw_rad += extra;
      const TurnedColumns listed = TurnColumns(body, runs, turn);
      const TurnedColumns unlisted = TurnColumns(body, runs, turn, /*list_voxels=*/false);
      const TurnedColumns half_listed = HalfTurnColumns(listed, h.pivot_m);
      const TurnedColumns half_unlisted = HalfTurnColumns(unlisted, h.pivot_m, /*list_voxels=*/false);
      for (const auto* pair : {&listed, &half_listed}) {
        const TurnedColumns& want = *pair;
        const TurnedColumns& got = pair == &listed ? unlisted : half_unlisted;
        ASSERT_TRUE(want.listed);
        ASSERT_FALSE(got.listed);
        EXPECT_TRUE(got.indices.empty());
        ASSERT_GT(want.NumOccupied(), 100);
        EXPECT_EQ(got.NumOccupied(), want.NumOccupied());
        EXPECT_EQ(PositionReference(got), PositionReference(want.grid, want.indices)) << yaw << " " << extra;
        for (int every : {1, 2, 7, 24, 48, 1000, 1 << 30}) {
          std::vector<int32_t> sample;
          for (int64_t v = 0; v < want.NumOccupied(); v += every) {
            sample.insert(sample.end(), &want.indices[3 * v], &want.indices[3 * v + 3]);
          }
          EXPECT_EQ(EveryNthVoxel(got, every), sample) << yaw << " " << extra << " every " << every;
          EXPECT_EQ(EveryNthVoxel(want, every), sample) << yaw << " " << extra << " every " << every;
        }
        const CarveResult copy = Materialize(want), copy_of_unlisted = Materialize(got);
        EXPECT_EQ(copy_of_unlisted.indices, copy.indices);
        EXPECT_EQ(copy_of_unlisted.occupancy, copy.occupancy);
        TurnedColumns now_listed = got;
        ListVoxels(&now_listed);
        EXPECT_TRUE(now_listed.listed);
        EXPECT_EQ(now_listed.indices, want.indices);
      }
    }
  }
  const CarveResult body = Body(0.3);
  const ColumnRuns runs = RunsOfColumns(body);
  EXPECT_THROW(EveryNthVoxel(TurnColumns(body, runs, EstimateHeading(body), false), 0), std::invalid_argument);
}

// The turned columns read through the source are the copy: every column's bytes, the listed
// voxels, and their half turn is the copy's half turn.
TEST(CanonicalPose, TurnedColumnsReadAsTheTurnedCopy) {
  for (double yaw : Yaws({0.0, 0.4, 1.2, -0.9, 2.5}, {-0.9, 2.5})) {
    const CarveResult body = Body(yaw);
    const Heading h = LatticeHeading(body);
    const ColumnRuns runs = RunsOfColumns(body);
    const TurnedColumns columns = TurnColumns(body, runs, h);
    const CarveResult copy = Materialize(columns);
    EXPECT_EQ(copy.indices, OccupiedInLinearOrder(copy)) << yaw;
    EXPECT_EQ(columns.indices, copy.indices) << yaw;
    const Eigen::Vector3i n = copy.grid.size_vox;
    int64_t mapped = 0;
    for (int x = 0; x < n.x(); ++x) {
      for (int y = 0; y < n.y(); ++y) {
        const int64_t from = columns.column_start[static_cast<size_t>(x) * n.y() + y];
        const uint8_t* want = &copy.occupancy[copy.grid.Linear(x, y, 0)];
        if (from < 0) {
          EXPECT_EQ(std::count(want, want + n.z(), 0), n.z()) << yaw << ": column " << x << ", " << y;
          continue;
        }
        ++mapped;
        EXPECT_TRUE(std::equal(want, want + n.z(), &body.occupancy[from])) << yaw << ": column " << x << ", " << y;
      }
    }
    EXPECT_GT(mapped, 0);
    const CarveResult half = Materialize(HalfTurnColumns(columns, h.pivot_m));
    const CarveResult half_of_copy = HalfTurn(copy, h.pivot_m);
    EXPECT_EQ(half.grid.origin_m, half_of_copy.grid.origin_m) << yaw;
    EXPECT_EQ(half.occupancy, half_of_copy.occupancy) << yaw;
    EXPECT_EQ(half.indices, half_of_copy.indices) << yaw;
  }
  // Runs of a carving whose indices are out of order are refused.
  CarveResult shuffled = Body(0.3);
  std::swap_ranges(shuffled.indices.begin(), shuffled.indices.begin() + 3, shuffled.indices.end() - 3);
  EXPECT_THROW(RunsOfColumns(shuffled), std::invalid_argument);
}

TEST(CanonicalPose, EmptyPersonStaysEmpty) {
  CarveResult empty;
  empty.grid = GridSpec{{0, 0, 0}, {4, 4, 4}, 0.01};
  empty.occupancy.assign(64, 0);
  EXPECT_EQ(TurnToHeading(empty, EstimateHeading(empty)).NumOccupied(), 0);
}

// The forest's position reference: the pivot a body was turned about (its centroid
// across) and the floor, whichever way the body faces and wherever its grid starts.
TEST(CanonicalPose, PositionReferenceIsThePivotAcrossAndTheFloorUp) {
  for (double yaw : Yaws({0.0, 1.2, 2.5}, {2.5})) {
    CarveResult body = Body(yaw);
    const Heading h = EstimateHeading(body);
    const CarveResult turned = TurnToHeading(body, h);
    const Eigen::Vector3i ref = PositionReference(turned);
    // The pivot's voxel in the turned grid (a turn about the pivot leaves it in place).
    const Eigen::Vector2d pivot_vox = (h.pivot_m - turned.grid.origin_m.head<2>()) / turned.grid.voxel_size_m;
    EXPECT_NEAR(ref.x(), pivot_vox.x() - 0.5, 1.0) << yaw;
    EXPECT_NEAR(ref.y(), pivot_vox.y() - 0.5, 1.0) << yaw;
    EXPECT_EQ(ref.z(), 0) << yaw;  // the grid starts on the floor
    // A grid that starts 12 voxels above the floor puts the floor at -12.
    body.grid.origin_m.z() = 0.12;
    EXPECT_EQ(PositionReference(body).z(), -12);
  }
  CarveResult empty;
  empty.grid = GridSpec{{0, 0, -0.05}, {4, 4, 4}, 0.01};
  empty.occupancy.assign(64, 0);
  EXPECT_EQ(PositionReference(empty), Eigen::Vector3i(0, 0, 5));
}

}  // namespace
}  // namespace voxmocap
