#include "voxmocap/carve/carver.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "test_scenes.h"
#include "test_sizes.h"

namespace voxmocap {
namespace {

using testing::RenderScene;
using testing::RingRig;
using testing::Room;

struct Case {
  const char* name;
  std::vector<Solid> objects;  // object ids are person labels
  int num_sensors;
};

std::vector<Case> Cases() {
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  return {
      {"sphere_3", {Solid::Sphere({0.05, -0.02, 1.0}, 0.25, 1)}, 3},
      {"sphere_4", {Solid::Sphere({0.05, -0.02, 1.0}, 0.25, 1)}, 4},
      {"box_3", {Solid::Box({0, 0.1, 0.9}, {0.15, 0.25, 0.35}, tilt, 1)}, 3},
      {"cylinder_4", {Solid::Cylinder({0, 0, 0.4}, {0.1, 0.05, 1.5}, 0.16, 1)}, 4},
      {"two_objects_4", {Solid::Sphere({-0.6, 0, 1.0}, 0.2, 1), Solid::Box({0.6, 0.1, 0.9}, {0.15, 0.15, 0.3},
                                                                         Eigen::Matrix3d::Identity(), 2)}, 4},
  };
}

GridSpec GridAround(const Solid& s, double pad = 0.25, double voxel_m = 0.01) {
  // A generous box around every test object.
  Eigen::Vector3d c = s.point;
  if (s.kind == Solid::Kind::kCylinder) c = 0.5 * (s.point + s.vector);
  const Eigen::Vector3d half = Eigen::Vector3d(0.35, 0.35, s.kind == Solid::Kind::kCylinder ? 0.7 : 0.45);
  GridSpec g;
  g.voxel_size_m = voxel_m;
  g.origin_m = ((c - half - Eigen::Vector3d::Constant(pad)) / voxel_m).array().floor() * voxel_m;
  g.size_vox = ((2 * (half + Eigen::Vector3d::Constant(pad))) / voxel_m).array().ceil().cast<int>();
  return g;
}

// The visual hull the geometry predicts, with continuous rays instead of pixels: for every
// sensor the ray through the voxel centre must meet the object first (or be occluded by
// another object) and the voxel must not lie in front of that surface by more than the
// tolerance. It differs from the carving only by pixel and millimetre rounding.
std::vector<uint8_t> PredictedHull(const Rig& rig, const AnalyticScene& scene, int person, const GridSpec& g,
                                   const CarveConfig& c) {
  std::vector<uint8_t> hull(g.NumVoxels(), 0);
  for (int ix = 0; ix < g.size_vox.x(); ++ix) {
    for (int iy = 0; iy < g.size_vox.y(); ++iy) {
      for (int iz = 0; iz < g.size_vox.z(); ++iz) {
        const Eigen::Vector3d v = g.Centre(ix, iy, iz);
        bool keep = true;
        for (const Sensor& s : rig.sensors) {
          const Eigen::Vector3d eye = s.CameraCentreWorld();
          const double z = (s.CameraFromWorld() * v.homogeneous()).z();
          uint8_t id = 0;
          // Along eye + t (v - eye), t = 1 at the voxel, and camera depth is t * z.
          const double t = scene.FirstHit(eye, v - eye, &id);
          const int label = id >= testing::kSceneryId ? 0 : id;
          const double surface_z = t * z;
          const bool free_space = z < surface_z - carve_detail::FreeSpaceTolerance(c, surface_z);
          // Background carves; so does free space in front of any person's surface.
          if (label == 0 || free_space) {
            keep = false;
            break;
          }
        }
        hull[g.Linear(ix, iy, iz)] = keep;
      }
    }
  }
  return hull;
}

std::vector<uint8_t> Dilate(const std::vector<uint8_t>& o, const GridSpec& g) {
  std::vector<uint8_t> out(o.size(), 0);
  const Eigen::Vector3i n = g.size_vox;
  for (int ix = 0; ix < n.x(); ++ix)
    for (int iy = 0; iy < n.y(); ++iy)
      for (int iz = 0; iz < n.z(); ++iz) {
        if (!o[g.Linear(ix, iy, iz)]) continue;
        for (int dx = -1; dx <= 1; ++dx)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
              const int x = ix + dx, y = iy + dy, z = iz + dz;
              if (x >= 0 && y >= 0 && z >= 0 && x < n.x() && y < n.y() && z < n.z()) out[g.Linear(x, y, z)] = 1;
            }
      }
  return out;
}

std::vector<uint8_t> Erode(const std::vector<uint8_t>& o, const GridSpec& g) {
  std::vector<uint8_t> inv(o.size());
  for (size_t i = 0; i < o.size(); ++i) inv[i] = !o[i];
  std::vector<uint8_t> d = Dilate(inv, g);
  for (auto& v : d) v = !v;
  return d;
}

int64_t Count(const std::vector<uint8_t>& o) { return std::count(o.begin(), o.end(), 1); }
int64_t CountNotIn(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  int64_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] && !b[i];
  return n;
}

class CarveGeometry : public ::testing::TestWithParam<int> {};

TEST_P(CarveGeometry, ContainsTheSolidAndStaysWithinThePredictedHull) {
  const Case c = Cases()[GetParam()];
  const Rig rig = RingRig(c.num_sensors);
  AnalyticScene scene{Room()};
  for (const Solid& s : c.objects) scene.solids.push_back(s);
  const auto frames = RenderScene(rig, scene);
  const CarveConfig config;
  // Reduced: 2 cm voxels over the same box (an eighth of the voxels); every solid, sensor
  // count and check stays.
  const double voxel_m = testing::ReducedTestSizes() ? 0.02 : 0.01;
  for (const Solid& object : c.objects) {
    const int person = object.object_id;
    const GridSpec grid = GridAround(object, 0.25, voxel_m);
    const CarveResult fast = Carve(rig, frames.Images(rig), person, grid, config);
    const CarveResult ref = CarveReference(rig, frames.Images(rig), person, grid, config);
    ASSERT_EQ(fast.occupancy, ref.occupancy) << c.name << ": fast and reference carvers disagree";
    ASSERT_EQ(fast.indices, ref.indices);

    // Every voxel well inside the solid survives.
    std::vector<uint8_t> solid(grid.NumVoxels(), 0);
    for (int ix = 0; ix < grid.size_vox.x(); ++ix)
      for (int iy = 0; iy < grid.size_vox.y(); ++iy)
        for (int iz = 0; iz < grid.size_vox.z(); ++iz)
          solid[grid.Linear(ix, iy, iz)] = object.Contains(grid.Centre(ix, iy, iz));
    const auto interior = Erode(solid, grid);
    EXPECT_GT(Count(interior), 1000);
    EXPECT_EQ(CountNotIn(interior, fast.occupancy), 0) << c.name << ": carving removed voxels inside the solid";

    // Nothing outside the predicted hull (one voxel of rounding allowed), and the hull's
    // core is all there.
    const auto hull = PredictedHull(rig, scene, person, grid, config);
    EXPECT_EQ(CountNotIn(fast.occupancy, Dilate(hull, grid)), 0) << c.name << ": voxels beyond the visual hull";
    EXPECT_EQ(CountNotIn(Erode(hull, grid), fast.occupancy), 0) << c.name << ": hull core missing";
    const double excess = static_cast<double>(Count(fast.occupancy)) / Count(solid);
    const double predicted_excess = static_cast<double>(Count(hull)) / Count(solid);
    EXPECT_NEAR(excess, predicted_excess, 0.05 * predicted_excess) << c.name;
    std::printf("%s person %d: solid %ld voxels, carved %ld (x%.3f), predicted hull x%.3f\n", c.name, person,
                static_cast<long>(Count(solid)), static_cast<long>(Count(fast.occupancy)), excess, predicted_excess);
  }
}

INSTANTIATE_TEST_SUITE_P(Solids, CarveGeometry, ::testing::Range(0, 5));

TEST(Carve, FourSensorsCarveTighterThanThree) {
  const Solid sphere = Solid::Sphere({0, 0, 1.0}, 0.25, 1);
  int64_t counts[2];
  for (int n : {3, 4}) {
    const Rig rig = RingRig(n);
    AnalyticScene scene{Room()};
    scene.solids.push_back(sphere);
    const auto frames = RenderScene(rig, scene);
    counts[n - 3] = Carve(rig, frames.Images(rig), 1, GridAround(sphere)).NumOccupied();
  }
  EXPECT_LT(counts[1], counts[0]);
}

// With a distorted sensor the fast carver tests voxel by voxel; with pinholes only it tests
// four voxels of a column at once where the CPU can (TestFourVoxels): both must agree with
// the reference.
class FastCarver : public ::testing::TestWithParam<bool> {};

TEST_P(FastCarver, MatchesReferenceWithEveryPolicy) {
  Rig rig = RingRig(3, 2.0);
  if (GetParam()) rig.sensors[1].intrinsics.distortion = {0.08, -0.15, 0.002, -0.001, 0.03};
  AnalyticScene scene{Room()};
  scene.solids.push_back(Solid::Sphere({0.1, 0, 1.0}, 0.3, 1));
  scene.solids.push_back(Solid::Box({-0.2, 0.6, 1.0}, {0.1, 0.1, 0.4}, Eigen::Matrix3d::Identity(), 2));
  auto frames = RenderScene(rig, scene);
  // Holes in the depth of one sensor, across the sphere.
  for (int row = 200; row < 260; ++row)
    for (int col = 0; col < 640; col += 3) frames.depth[0][row * 640 + col] = 0;
  // And a band of free space beyond range in another (segmentation's kNoSurfaceLabel).
  for (int row = 0; row < 60; ++row)
    for (int col = 0; col < 640; ++col) {
      frames.depth[2][row * 640 + col] = 0;
      frames.labels[2][row * 640 + col] = kNoSurfaceLabel;
    }
  // A grid larger than the sensors' views, reaching behind one of them, and one around the
  // solids only, which every sensor sees in a part of its image (the windows of the integral
  // images), its sizes no multiple of the blocks'.
  GridSpec large;
  large.origin_m = {-1.0, -1.0, 0.2};
  large.size_vox = {150, 130, 90};
  large.voxel_size_m = 0.015;
  GridSpec tight;
  tight.origin_m = {-0.31, -0.33, 0.55};
  tight.size_vox = {47, 69, 61};
  tight.voxel_size_m = 0.015;
  // Reduced: coarser voxels over the same boxes, and every policy bit still both ways
  // (0, 5, 10, 15 set and clear each bit; 7 and 11 add the other two floor / min-views cases).
  const bool reduced = testing::ReducedTestSizes();
  if (reduced) {
    large.size_vox = {50, 44, 30};
    large.voxel_size_m = 0.045;
    tight.size_vox = {17, 23, 21};
    tight.voxel_size_m = 0.045;
  }
  for (const GridSpec& grid : {large, tight}) {
    for (int policies = 0; policies < 16; ++policies) {
      if (reduced && policies != 0 && policies != 5 && policies != 10 && policies != 15 && policies != 7 &&
          policies != 11)
        continue;
      CarveConfig c;
      c.outside_image = policies & 1 ? CarvePolicy::kCarve : CarvePolicy::kKeep;
      c.no_reading = policies & 2 ? CarvePolicy::kCarve : CarvePolicy::kKeep;
      c.occluded = policies & 4 ? CarvePolicy::kCarve : CarvePolicy::kKeep;
      c.behind_scene = policies & 8 ? CarvePolicy::kCarve : CarvePolicy::kKeep;
      if (policies % 3 == 1) c.behind_scene_min_views = 1;
      if (policies % 3 == 2) c.floor_z_m = 0.6;  // cuts through the grid
      for (int person : {1, 2}) {
        const auto fast = Carve(rig, frames.Images(rig), person, grid, c);
        const auto ref = CarveReference(rig, frames.Images(rig), person, grid, c);
        EXPECT_EQ(fast.occupancy, ref.occupancy)
            << "policies " << policies << " person " << person << " grid " << grid.size_vox.transpose();
        EXPECT_GT(fast.NumOccupied(), 0);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(DistortedOrNot, FastCarver, ::testing::Bool(),
                         [](const ::testing::TestParamInfo<bool>& p) { return p.param ? "distorted" : "pinholes"; });

TEST(Carve, PoliciesDecideUntestableVoxels) {
  const Rig rig = RingRig(3);
  const Solid sphere = Solid::Sphere({0, 0, 1.0}, 0.25, 1);
  AnalyticScene scene{Room()};
  scene.solids.push_back(sphere);
  auto frames = RenderScene(rig, scene);
  const GridSpec grid = GridAround(sphere);
  const int64_t base = Carve(rig, frames.Images(rig), 1, grid).NumOccupied();

  // A hole over the whole sphere in one sensor: KEEP lets the others decide, CARVE empties it.
  auto holed = frames;
  for (int i = 0; i < 640 * 480; ++i)
    if (holed.labels[0][i] == 1) holed.depth[0][i] = 0;
  CarveConfig keep, carve_holes;
  carve_holes.no_reading = CarvePolicy::kCarve;
  EXPECT_GE(Carve(rig, holed.Images(rig), 1, grid, keep).NumOccupied(), base);
  EXPECT_EQ(Carve(rig, holed.Images(rig), 1, grid, carve_holes).NumOccupied(), 0);

  // A grid reaching outside every image: KEEP keeps the unseen voxels, CARVE removes them.
  GridSpec wide = grid;
  wide.origin_m.z() = 1.0;
  wide.size_vox.z() = 300;  // up to 4 m, above every sensor's view
  CarveConfig carve_outside;
  carve_outside.outside_image = CarvePolicy::kCarve;
  const int64_t kept = Carve(rig, frames.Images(rig), 1, wide).NumOccupied();
  const int64_t carved = Carve(rig, frames.Images(rig), 1, wide, carve_outside).NumOccupied();
  EXPECT_GT(kept, carved + 10000);
}

TEST(Carve, OccludedPersonKeepsItsVolumeUnderKeepPolicy) {
  // Sensor 0 sees the box through the sphere in front of it.
  const Rig rig = RingRig(3, 2.5, 1.0, {0, 0, 1.0}, 0.0);
  const Eigen::Vector3d eye = rig.sensors[0].CameraCentreWorld();
  const Solid box = Solid::Box({0, 0, 1.0}, {0.12, 0.12, 0.2}, Eigen::Matrix3d::Identity(), 2);
  const Solid sphere = Solid::Sphere(eye + 0.5 * (Eigen::Vector3d(0, 0, 1.0) - eye), 0.25, 1);
  AnalyticScene scene{Room()};
  scene.solids.push_back(box);
  scene.solids.push_back(sphere);
  const auto frames = RenderScene(rig, scene);
  const GridSpec grid = GridAround(box, 0.1);
  CarveConfig occluded_carves;
  occluded_carves.occluded = CarvePolicy::kCarve;
  const auto kept = Carve(rig, frames.Images(rig), 2, grid);
  const auto lost = Carve(rig, frames.Images(rig), 2, grid, occluded_carves);
  int64_t inside = 0, inside_kept = 0, inside_lost = 0;
  for (int ix = 0; ix < grid.size_vox.x(); ++ix)
    for (int iy = 0; iy < grid.size_vox.y(); ++iy)
      for (int iz = 0; iz < grid.size_vox.z(); ++iz) {
        if (!box.Contains(grid.Centre(ix, iy, iz))) continue;
        ++inside;
        inside_kept += kept.occupancy[grid.Linear(ix, iy, iz)];
        inside_lost += lost.occupancy[grid.Linear(ix, iy, iz)];
      }
  EXPECT_GT(inside_kept, 0.97 * inside);
  EXPECT_LT(inside_lost, 0.5 * inside);
}

// Scenery in front of a person for one sensor hides it there; two sensors still see it, so
// under the default the person keeps its volume, and the silhouette rule (behind_scene =
// kCarve) loses it. Scenery that hides voxels from every sensor still goes.
TEST(Carve, SceneryInFrontOfOneSensorKeepsThePersonItHides) {
  const Rig rig = RingRig(3, 2.5, 1.0, {0, 0, 1.0}, 0.0);
  const Eigen::Vector3d eye = rig.sensors[0].CameraCentreWorld();
  const Solid box = Solid::Box({0, 0, 1.0}, {0.12, 0.12, 0.2}, Eigen::Matrix3d::Identity(), 1);
  // A piece of furniture (scenery: label 0) between sensor 0 and the person.
  const Solid table = Solid::Sphere(eye + 0.5 * (Eigen::Vector3d(0, 0, 1.0) - eye), 0.3, testing::kSceneryId + 10);
  // And one beside the person, inside its grid, hidden from every sensor inside.
  const Solid chest = Solid::Box({0.3, 0.0, 1.0}, {0.08, 0.08, 0.08}, Eigen::Matrix3d::Identity(), testing::kSceneryId + 11);
  AnalyticScene scene{Room()};
  for (const Solid& s : {box, table, chest}) scene.solids.push_back(s);
  const auto frames = RenderScene(rig, scene);
  GridSpec grid = GridAround(box, 0.1);
  CarveConfig silhouette;
  silhouette.behind_scene = CarvePolicy::kCarve;
  const auto kept = Carve(rig, frames.Images(rig), 1, grid);
  const auto lost = Carve(rig, frames.Images(rig), 1, grid, silhouette);
  EXPECT_EQ(kept.occupancy, CarveReference(rig, frames.Images(rig), 1, grid).occupancy);
  int64_t inside = 0, inside_kept = 0, inside_lost = 0, chest_in = 0, chest_kept = 0;
  for (int ix = 0; ix < grid.size_vox.x(); ++ix)
    for (int iy = 0; iy < grid.size_vox.y(); ++iy)
      for (int iz = 0; iz < grid.size_vox.z(); ++iz) {
        const Eigen::Vector3d c = grid.Centre(ix, iy, iz);
        const int64_t i = grid.Linear(ix, iy, iz);
        if (box.Contains(c)) {
          ++inside;
          inside_kept += kept.occupancy[i];
          inside_lost += lost.occupancy[i];
        }
        if (chest.Contains(c)) {
          ++chest_in;
          chest_kept += kept.occupancy[i];
        }
      }
  ASSERT_GT(chest_in, 0);
  EXPECT_GT(inside_kept, 0.97 * inside);
  EXPECT_LT(inside_lost, 0.5 * inside);
  EXPECT_LT(chest_kept, 0.05 * chest_in);
}

// Nothing sees under the floor: voxels below floor_z_m go, whatever the sensors say.
TEST(Carve, NothingBelowTheFloorSurvives) {
  const Rig rig = RingRig(3);
  const Solid sphere = Solid::Sphere({0, 0, 1.0}, 0.25, 1);
  AnalyticScene scene{Room()};
  scene.solids.push_back(sphere);
  const auto frames = RenderScene(rig, scene);
  const GridSpec grid = GridAround(sphere);
  CarveConfig floor_high;
  floor_high.floor_z_m = 1.0;
  const auto cut = Carve(rig, frames.Images(rig), 1, grid, floor_high);
  EXPECT_EQ(cut.occupancy, CarveReference(rig, frames.Images(rig), 1, grid, floor_high).occupancy);
  const auto whole = Carve(rig, frames.Images(rig), 1, grid);
  EXPECT_GT(cut.NumOccupied(), 0);
  EXPECT_LT(cut.NumOccupied(), 0.6 * whole.NumOccupied());
  for (int64_t i = 0; i < cut.NumOccupied(); ++i) EXPECT_GE(grid.Centre(cut.indices[3 * i], cut.indices[3 * i + 1], cut.indices[3 * i + 2]).z(), 1.0);
  CarveConfig bad;
  bad.floor_z_m = std::nan("");
  EXPECT_THROW(Carve(rig, frames.Images(rig), 1, grid, bad), std::invalid_argument);
}

TEST(Carve, CarvePersonsGivesEachPersonItsOwnGrid) {
  const Rig rig = RingRig(4);
  AnalyticScene scene{Room()};
  const Solid a = Solid::Sphere({-0.7, 0, 1.0}, 0.2, 1);
  const Solid b = Solid::Cylinder({0.7, 0.2, 0.5}, {0.7, 0.2, 1.4}, 0.15, 2);
  scene.solids.push_back(a);
  scene.solids.push_back(b);
  const auto frames = RenderScene(rig, scene);
  const auto results = CarvePersons(rig, frames.Images(rig), 3, 0.01, 0.05);
  ASSERT_EQ(results.size(), 3u);
  for (int p = 0; p < 2; ++p) {
    const Solid& s = p == 0 ? a : b;
    const auto& r = results[p];
    ASSERT_GT(r.NumOccupied(), 0);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (int64_t i = 0; i < r.NumOccupied(); ++i)
      mean += r.grid.Centre(r.indices[3 * i], r.indices[3 * i + 1], r.indices[3 * i + 2]);
    mean /= r.NumOccupied();
    const Eigen::Vector3d centre = s.kind == Solid::Kind::kSphere ? s.point : 0.5 * (s.point + s.vector);
    EXPECT_LT((mean - centre).norm(), 0.05) << "person " << p + 1;
  }
  EXPECT_EQ(results[2].NumOccupied(), 0);  // nobody has label 3
}

TEST(Carve, RejectsBadInput) {
  const Rig rig = RingRig(3);
  AnalyticScene scene{Room()};
  const auto frames = RenderScene(rig, scene);
  auto images = frames.Images(rig);
  GridSpec grid{{0, 0, 0}, {10, 10, 10}, 0.01};
  EXPECT_THROW(Carve(rig, images, 0, grid), std::invalid_argument);
  EXPECT_THROW(Carve(rig, {images[0], images[1]}, 1, grid), std::invalid_argument);
  auto wrong = images;
  wrong[2].depth.width = 320;
  EXPECT_THROW(Carve(rig, wrong, 1, grid), std::invalid_argument);
  GridSpec empty{{0, 0, 0}, {0, 10, 10}, 0.01};
  EXPECT_THROW(Carve(rig, images, 1, empty), std::invalid_argument);
  GridSpec huge{{0, 0, 0}, {100000, 100000, 100000}, 0.01};
  EXPECT_THROW(Carve(rig, images, 1, huge), std::invalid_argument);
  CarveConfig bad;
  bad.free_space_tolerance_m = -1;
  EXPECT_THROW(Carve(rig, images, 1, grid, bad), std::invalid_argument);
  EXPECT_THROW(GridAroundPoints({}, 0.01, 0.05), std::invalid_argument);
}

TEST(GridAroundPoints, IsTheGridAroundThePointsBox) {
  const std::vector<Eigen::Vector3f> points{{0.013f, -1.2f, 0.4f}, {0.9f, 0.31f, 1.77f}, {-0.25f, 0.0f, 0.02f}};
  const GridSpec a = GridAroundPoints(points, 0.01, 0.05);
  const GridSpec b = GridAroundBox({-0.25f, -1.2f, 0.02f}, {0.9f, 0.31f, 1.77f}, 0.01, 0.05);
  EXPECT_EQ(a.origin_m, b.origin_m);
  EXPECT_EQ(a.size_vox, b.size_vox);
  EXPECT_THROW(GridAroundBox({0, 0, 0}, {1, 1, 1}, 0.0, 0.05), std::invalid_argument);
}

}  // namespace
// The occupied-index scan (shared by the carver and the turn) against a plain triple loop:
// odd sizes (slabs not a multiple of 8 bytes), any nonzero byte, empty slabs, 1 or 2 cores.
TEST(Carve, OccupiedIndicesAreTheNonzeroVoxelsInLinearOrder) {
  uint64_t state = 7;
  auto next = [&state] { return (state = state * 6364136223846793005ULL + 1442695040888963407ULL) >> 33; };
  for (const Eigen::Vector3i n : {Eigen::Vector3i(13, 7, 11), Eigen::Vector3i(5, 1, 3), Eigen::Vector3i(1, 1, 1),
                                  Eigen::Vector3i(40, 9, 17), Eigen::Vector3i(3, 4, 64)}) {
    std::vector<uint8_t> occ(int64_t{n.x()} * n.y() * n.z(), 0);
    for (uint8_t& v : occ) v = next() % 5 == 0 ? static_cast<uint8_t>(1 + next() % 255) : 0;
    for (int y = 0; y < n.y(); ++y)
      for (int z = 0; z < n.z(); ++z) occ[(int64_t{n.x() / 2} * n.y() + y) * n.z() + z] = 0;  // an empty slab
    std::vector<int32_t> expect;
    for (int x = 0; x < n.x(); ++x)
      for (int y = 0; y < n.y(); ++y)
        for (int z = 0; z < n.z(); ++z)
          if (occ[(int64_t{x} * n.y() + y) * n.z() + z]) expect.insert(expect.end(), {x, y, z});
    for (int threads : {1, 2}) EXPECT_EQ(OccupiedIndices(occ, n, threads), expect) << n.transpose();
    std::fill(occ.begin(), occ.end(), 0);
    EXPECT_TRUE(OccupiedIndices(occ, n).empty());
  }
  EXPECT_THROW(OccupiedIndices(std::vector<uint8_t>(10, 1), Eigen::Vector3i(2, 2, 2)), std::invalid_argument);
}

}  // namespace voxmocap
