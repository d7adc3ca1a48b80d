#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>

#include <Eigen/Geometry>

#include "test_scenes.h"
#include "voxmocap/calibrate/ball_detector.h"
#include "voxmocap/calibrate/floor_plane.h"
#include "voxmocap/calibrate/track_registration.h"
#include "voxmocap/render/sensor_model.h"

namespace voxmocap {
namespace {

using testing::LookAt;
using testing::RingRig;
using testing::Room;

double RotationErrorDeg(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle() * 180.0 / M_PI;
}

// A smooth path through the capture volume (world frame), time in seconds.
Eigen::Vector3d BallPath(double t) {
  return {0.7 * std::sin(1.9 * t + 0.3) + 0.2 * std::sin(4.1 * t), 0.6 * std::sin(2.7 * t + 1.1),
          1.1 + 0.5 * std::sin(2.3 * t + 2.0)};
}

TEST(RigidAlign, RecoversAKnownTransformExactly) {
  Eigen::Matrix4d truth = Eigen::Matrix4d::Identity();
  truth.block<3, 3>(0, 0) = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  truth.block<3, 1>(0, 3) = Eigen::Vector3d(0.5, -1.2, 2.0);
  std::vector<Eigen::Vector3d> a, b;
  for (int i = 0; i < 20; ++i) {
    a.push_back(BallPath(0.1 * i));
    b.push_back(truth.block<3, 3>(0, 0) * a.back() + truth.block<3, 1>(0, 3));
  }
  EXPECT_LT((RigidAlign(a, b) - truth).norm(), 1e-9);
  EXPECT_THROW(RigidAlign({a[0], a[1]}, {b[0], b[1]}), std::invalid_argument);
}

TEST(CatmullRom, InterpolatesKnotsAndLinesExactly) {
  std::vector<Eigen::Vector3d> knots;
  for (int k = 0; k < 6; ++k) knots.push_back(Eigen::Vector3d(k, 2 * k, -k));
  Eigen::Vector3d v;
  const Eigen::Vector3d x = CatmullRom(knots, 10.0, 2.0, 15.0, &v);  // knot 2.5
  EXPECT_NEAR((x - Eigen::Vector3d(2.5, 5, -2.5)).norm(), 0, 1e-12);
  EXPECT_NEAR((v - Eigen::Vector3d(0.5, 1, -0.5)).norm(), 0, 1e-12);
  EXPECT_NEAR((CatmullRom(knots, 10.0, 2.0, 14.0) - knots[2]).norm(), 0, 1e-12);
}

// Tracks of a ring of sensors watching the ball: camera-frame centres at the sensors'
// own clocks (true time = stamp + offset).
struct Synthetic {
  Rig rig;
  std::vector<double> offsets_us;
  std::vector<BallTrack> tracks;
};

Synthetic MakeTracks(int num_sensors, int frames, double noise_m, double outlier_share, uint32_t seed,
                     bool uneven_heights = false) {
  Synthetic out;
  out.rig = RingRig(num_sensors, 2.6, 1.3, {0, 0, 1.0});
  if (uneven_heights) {
    for (int s = 0; s < num_sensors; ++s) {
      Eigen::Vector3d eye = out.rig.sensors[s].CameraCentreWorld();
      eye.z() = 0.6 + 0.5 * s;
      out.rig.sensors[s].world_from_camera = LookAt(eye, {0, 0, 1.0});
    }
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0, 1);
  std::uniform_real_distribution<double> uni(0, 1);
  const double period = 1e6 / 30;
  for (int s = 0; s < num_sensors; ++s) {
    const double offset = s == 0 ? 0.0 : (s % 2 ? 1 : -1) * (4000.0 + 3100.0 * s);
    out.offsets_us.push_back(offset);
    BallTrack track;
    track.name = out.rig.sensors[s].name;
    const Eigen::Matrix4d camera_from_world = out.rig.sensors[s].CameraFromWorld();
    for (int f = 0; f < frames; ++f) {
      const int64_t stamp = 1000000 + static_cast<int64_t>(std::llround(f * period));
      const Eigen::Vector3d world = BallPath((stamp + offset) * 1e-6);
      Eigen::Vector3d c = camera_from_world.block<3, 3>(0, 0) * world + camera_from_world.block<3, 1>(0, 3);
      c += noise_m * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      if (uni(rng) < outlier_share) c += Eigen::Vector3d(0.5 * gauss(rng), 0.5 * gauss(rng), 0.3 + uni(rng));
      track.timestamps_us.push_back(stamp);
      track.centres_m.push_back(c);
    }
    out.tracks.push_back(track);
  }
  return out;
}

struct Errors {
  double rotation_deg = 0, translation_m = 0, offset_us = 0;
};

Errors MaxErrors(const Synthetic& syn, const TrackRegistration& reg);

// The figures behind a test's bounds, in its output.
void Print(const char* what, const Errors& e) {
  std::printf("%s: rotation %.4f deg, translation %.2f mm, time offset %.0f us\n", what, e.rotation_deg,
              1e3 * e.translation_m, e.offset_us);
}

Errors MaxErrors(const Synthetic& syn, const TrackRegistration& reg) {
  Errors e;
  const Eigen::Matrix4d ref_from_world = syn.rig.sensors[0].CameraFromWorld();
  for (size_t s = 1; s < syn.tracks.size(); ++s) {
    const Eigen::Matrix4d truth = ref_from_world * syn.rig.sensors[s].world_from_camera;
    const Eigen::Matrix4d& got = reg.sensors[s].reference_from_camera;
    e.rotation_deg = std::max(e.rotation_deg, RotationErrorDeg(truth.block<3, 3>(0, 0), got.block<3, 3>(0, 0)));
    e.translation_m = std::max(e.translation_m, (truth.block<3, 1>(0, 3) - got.block<3, 1>(0, 3)).norm());
    e.offset_us = std::max(e.offset_us, std::abs(reg.sensors[s].time_offset_us - syn.offsets_us[s]));
  }
  return e;
}

TEST(RegisterTracks, RecoversPosesAndOffsetsExactlyWithoutNoise) {
  const Synthetic syn = MakeTracks(3, 90, 0.0, 0.0, 1);
  const TrackRegistration reg = RegisterTracks(syn.tracks, {});
  const Errors e = MaxErrors(syn, reg);
  Print("no noise", e);
  EXPECT_LT(e.rotation_deg, 0.01);
  EXPECT_LT(e.translation_m, 0.0005);
  EXPECT_LT(e.offset_us, 50);
  EXPECT_EQ(reg.sensors[1].num_used, 90);
  EXPECT_LT(reg.sensors[2].rms_m, 0.0005);
}

TEST(RegisterTracks, BoundedErrorWithNoiseOnFourSensorsOfUnevenHeights) {
  const Synthetic syn = MakeTracks(4, 120, 0.004, 0.0, 2, true);
  const TrackRegistration reg = RegisterTracks(syn.tracks, {});
  const Errors e = MaxErrors(syn, reg);
  Print("4 mm noise, 4 sensors", e);
  EXPECT_LT(e.rotation_deg, 0.3);
  EXPECT_LT(e.translation_m, 0.005);
  EXPECT_LT(e.offset_us, 2000);
  for (const auto& s : reg.sensors) EXPECT_GE(s.num_used, 114);  // few good centres lost
}

TEST(RegisterTracks, RejectsOutliers) {
  const Synthetic syn = MakeTracks(3, 120, 0.003, 0.1, 3);
  const TrackRegistration reg = RegisterTracks(syn.tracks, {});
  const Errors e = MaxErrors(syn, reg);
  Print("3 mm noise, 10 % outliers", e);
  EXPECT_LT(e.rotation_deg, 0.3);
  EXPECT_LT(e.translation_m, 0.005);
  EXPECT_LT(e.offset_us, 2000);
  // The outliers are the centres moved by 30 cm or more: each must be flagged.
  for (size_t s = 0; s < syn.tracks.size(); ++s) {
    const Eigen::Matrix4d cfw = syn.rig.sensors[s].CameraFromWorld();
    for (size_t i = 0; i < syn.tracks[s].centres_m.size(); ++i) {
      const Eigen::Vector3d truth =
          cfw.block<3, 3>(0, 0) * BallPath((syn.tracks[s].timestamps_us[i] + syn.offsets_us[s]) * 1e-6) +
          cfw.block<3, 1>(0, 3);
      if ((syn.tracks[s].centres_m[i] - truth).norm() > 0.1) {
        EXPECT_FALSE(reg.sensors[s].used[i]) << "sensor " << s << " centre " << i;
      }
    }
    EXPECT_GE(reg.sensors[s].num_used, 95);
  }
}

TEST(RegisterTracks, NamesTheSensorThatNeverSawTheBall) {
  Synthetic syn = MakeTracks(3, 60, 0.0, 0.0, 4);
  syn.tracks[2].timestamps_us.clear();
  syn.tracks[2].centres_m.clear();
  try {
    RegisterTracks(syn.tracks, {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'cam2'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("found in 0 frames"), std::string::npos) << e.what();
  }
}

TEST(RegisterTracks, NamesASensorWithNoCommonViewOfTheReference) {
  Synthetic syn = MakeTracks(3, 120, 0.0, 0.0, 5);
  // cam1 sees the ball only in the second half, the reference only in the first.
  syn.tracks[0].timestamps_us.resize(50);
  syn.tracks[0].centres_m.resize(50);
  syn.tracks[1].timestamps_us.erase(syn.tracks[1].timestamps_us.begin(), syn.tracks[1].timestamps_us.begin() + 70);
  syn.tracks[1].centres_m.erase(syn.tracks[1].centres_m.begin(), syn.tracks[1].centres_m.begin() + 70);
  try {
    RegisterTracks(syn.tracks, {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'cam1'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no common view"), std::string::npos) << e.what();
  }
}

TEST(RegisterTracks, RefusesABallMovedAlongALine) {
  Synthetic syn = MakeTracks(2, 60, 0.0, 0.0, 6);
  for (auto& track : syn.tracks) {
    for (size_t i = 0; i < track.centres_m.size(); ++i) track.centres_m[i] = Eigen::Vector3d(0.01 * i, 0, 2.0);
  }
  EXPECT_THROW(RegisterTracks(syn.tracks, {}), std::invalid_argument);
}

// The ball (and a stick holding it) in the room, rendered into one sensor.
struct BallScene {
  Sensor sensor;
  std::vector<uint16_t> background, depth;
};

BallScene RenderBall(const Eigen::Vector3d& centre, double radius, bool stick, bool noise, uint64_t seed) {
  BallScene out;
  out.sensor = RingRig(1, 2.6, 1.3, {0, 0, 1.0}).sensors[0];
  AnalyticScene room{Room()};
  AnalyticScene scene = room;
  scene.solids.push_back(Solid::Sphere(centre, radius, 1));
  if (stick) scene.solids.push_back(Solid::Cylinder(centre, centre + Eigen::Vector3d(0.3, 0.2, -1.0), 0.015, 2));
  std::vector<uint8_t> ids;
  room.Render(out.sensor, 8.0, &out.background, &ids);
  scene.Render(out.sensor, 8.0, &out.depth, &ids);
  if (noise) {
    const Intrinsics& k = out.sensor.intrinsics;
    out.background = ApplySensorModel(k, {out.background.data(), k.width, k.height}, SensorModelConfig{}, seed);
    out.depth = ApplySensorModel(k, {out.depth.data(), k.width, k.height}, SensorModelConfig{}, seed + 1);
  }
  return out;
}

Eigen::Vector3d TrueCentreCamera(const BallScene& scene, const Eigen::Vector3d& world) {
  const Eigen::Matrix4d cfw = scene.sensor.CameraFromWorld();
  return cfw.block<3, 3>(0, 0) * world + cfw.block<3, 1>(0, 3);
}

TEST(DetectBall, FindsTheCentreOfACleanBall) {
  const Eigen::Vector3d centre(0.3, -0.2, 1.1);
  const BallScene scene = RenderBall(centre, 0.2, false, false, 1);
  const Intrinsics& k = scene.sensor.intrinsics;
  BallDetectorConfig config;
  config.radius_m = 0.2;
  const BallDetection d =
      DetectBall(k, {scene.depth.data(), k.width, k.height}, {scene.background.data(), k.width, k.height}, config);
  ASSERT_TRUE(d.found);
  EXPECT_LT((d.centre_m - TrueCentreCamera(scene, centre)).norm(), 0.002);
  EXPECT_NEAR(d.fitted_radius_m, 0.2, 0.005);
}

TEST(DetectBall, BoundedErrorWithSensorNoiseAndAStick) {
  BallDetectorConfig config;
  config.radius_m = 0.2;
  double worst = 0;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d centre(0.5 * std::sin(i), 0.5 * std::cos(1.3 * i), 0.7 + 0.15 * i);
    const BallScene scene = RenderBall(centre, 0.2, true, true, 100 + i);
    const Intrinsics& k = scene.sensor.intrinsics;
    const BallDetection d =
        DetectBall(k, {scene.depth.data(), k.width, k.height}, {scene.background.data(), k.width, k.height}, config);
    ASSERT_TRUE(d.found) << i;
    worst = std::max(worst, (d.centre_m - TrueCentreCamera(scene, centre)).norm());
  }
  std::printf("ball centre with sensor noise and a stick: worst error %.2f mm\n", 1e3 * worst);
  EXPECT_LT(worst, 0.01);
}

TEST(DetectBall, FindsNothingInTheEmptyRoomOrForTheWrongRadius) {
  const BallScene scene = RenderBall({0, 0, 1.0}, 0.2, false, true, 7);
  const Intrinsics& k = scene.sensor.intrinsics;
  BallDetectorConfig config;
  config.radius_m = 0.2;
  EXPECT_FALSE(DetectBall(k, {scene.background.data(), k.width, k.height},
                          {scene.background.data(), k.width, k.height}, config)
                   .found);
  config.radius_m = 0.08;  // a ball 2.5 times smaller than the one in view
  const BallDetection d =
      DetectBall(k, {scene.depth.data(), k.width, k.height}, {scene.background.data(), k.width, k.height}, config);
  EXPECT_FALSE(d.found);
  config.radius_m = 0;
  EXPECT_THROW(DetectBall(k, {scene.depth.data(), k.width, k.height},
                          {scene.background.data(), k.width, k.height}, config),
               std::invalid_argument);
}

TEST(FloorPlane, FitsTheFloorOfANoisyRoomAndBuildsTheWorldFrame) {
  const BallScene scene = RenderBall({0, 0, 1.0}, 0.2, false, true, 9);
  const Sensor& s = scene.sensor;
  const Intrinsics& k = s.intrinsics;
  std::vector<Eigen::Vector3d> points;
  std::vector<double> z;
  BackProjectSubsampled(k, {scene.background.data(), k.width, k.height}, Eigen::Matrix4d::Identity(), 2, &points, &z);
  const FloorPlane floor = FitFloorPlane(points, z, Eigen::Vector3d(0, -1, 0), FloorConfig{});
  // The true floor in the camera frame: normal R^T z, through the camera's height.
  const Eigen::Matrix4d cfw = s.CameraFromWorld();
  const Eigen::Vector3d n_true = cfw.block<3, 3>(0, 0) * Eigen::Vector3d::UnitZ();
  const double angle_deg = std::acos(std::min(1.0, floor.normal.dot(n_true))) * 180 / M_PI;
  std::printf("floor of one sensor: %.3f deg, height %.2f mm off\n", angle_deg,
              1e3 * (floor.offset_m - s.CameraCentreWorld().z()));
  EXPECT_LT(angle_deg, 0.2);
  EXPECT_NEAR(floor.offset_m, s.CameraCentreWorld().z(), 0.005);

  const Eigen::Matrix4d world_from_camera = WorldFromFloor(floor, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(0, 0, 2.6));
  // The camera stands at its height above the floor; its axis points along +x.
  EXPECT_NEAR(world_from_camera(2, 3), 1.3, 0.005);
  const Eigen::Vector3d axis = world_from_camera.block<3, 1>(0, 2);
  EXPECT_NEAR(axis.y(), 0, 1e-9);
  EXPECT_GT(axis.x(), 0.9);
  const Eigen::Matrix3d rotation = world_from_camera.block<3, 3>(0, 0);
  EXPECT_NEAR(rotation.determinant(), 1.0, 1e-9);
  // The centre point's foot is the origin.
  const Eigen::Vector4d c = world_from_camera * Eigen::Vector4d(0, 0, 2.6, 1);
  EXPECT_NEAR(c.x(), 0, 1e-9);
  EXPECT_NEAR(c.y(), 0, 1e-9);
}

}  // namespace
}  // namespace voxmocap
