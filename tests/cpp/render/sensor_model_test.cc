#include "voxmocap/render/sensor_model.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <cstdio>
#include <set>

#include "test_scenes.h"

namespace voxmocap {
namespace {

using testing::LookAt;

// A camera at (0, 0, 1) looking along world +Y: image right is world +X, image down -Z.
Sensor FrontCamera() {
  Sensor s;
  s.name = "c";
  s.world_from_camera = LookAt({0, 0, 1}, {0, 1, 1});
  return s;
}

struct Image {
  std::vector<uint16_t> depth;
  std::vector<uint8_t> ids;
  DepthView view() const { return {depth.data(), 640, 480}; }
};

Image Render(const Sensor& s, const std::vector<Solid>& solids) {
  Image im;
  AnalyticScene{solids}.Render(s, 20.0, &im.depth, &im.ids);
  return im;
}

Solid Wall(double y, uint8_t id = 1) { return Solid::Plane({0, y, 0}, {0, -1, 0}, id); }

// A box whose front face is at depth z_near, centred on the optical axis, 0.6 m square.
Solid BoxAt(double z_near, uint8_t id = 2) {
  return Solid::Box({0, z_near + 0.15, 1}, {0.3, 0.15, 0.3}, Eigen::Matrix3d::Identity(), id);
}

SensorModelConfig Only(bool SensorModelConfig::*flag) {
  SensorModelConfig c = SensorModelConfig::AllOff();
  c.*flag = true;
  return c;
}

double FocalBaseline(const SensorModelConfig& c) { return 570.3 * c.baseline_m; }

TEST(SensorModel, EveryEffectOffIsTheIdentity) {
  auto solids = testing::Room();
  solids.push_back(BoxAt(1.5));
  solids.push_back(Solid::Sphere({0.8, 2.0, 1.2}, 0.2, 3));
  const Image im = Render(FrontCamera(), solids);
  // Nothing-hit pixels (0) too: look up at the sky through a room without a ceiling.
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), SensorModelConfig::AllOff(), 7);
  EXPECT_EQ(out, im.depth);
}

TEST(SensorModel, QuantisationOnlyGivesLevelsWithinHalfAStep) {
  const SensorModelConfig c = Only(&SensorModelConfig::quantisation_enabled);
  const double fb = FocalBaseline(c);
  // Fronto-parallel walls at 1, 2, 3 m and a slanted wall covering 0.9 to 3.8 m.
  std::vector<std::vector<Solid>> scenes = {{Wall(1)}, {Wall(2)}, {Wall(3)}};
  scenes.push_back({Solid::Plane({0, 2.0, 0}, Eigen::Vector3d(-1.2, -1, 0).normalized(), 1)});
  for (const auto& solids : scenes) {
    const Image im = Render(FrontCamera(), solids);
    const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 1);
    std::set<uint16_t> values;
    for (size_t i = 0; i < out.size(); ++i) {
      if (!im.depth[i]) continue;
      ASSERT_GT(out[i], 0);
      const double z = out[i] * 1e-3;
      const double level_index = std::round(8 * fb / z);  // disparity in 1/8 px
      const double level_mm = 1000 * fb * 8 / level_index;
      ASSERT_LE(std::fabs(out[i] - level_mm), 0.51) << "not a quantisation level: " << out[i];
      const double truth = im.depth[i] * 1e-3;
      ASSERT_LE(std::fabs(z - truth), 0.5 * DepthStepM(Intrinsics{}, c, truth) * 1.01 + 0.0005)
          << "clean " << im.depth[i] << " mm, measured " << out[i];
      values.insert(out[i]);
    }
    if (solids.size() == 1 && values.size() > 1) {
      // The slanted wall: the levels are the expected z^2 steps apart (1.17 cm at 2 m).
      auto it = values.lower_bound(2000);
      const double step = (*std::next(it) - *it) * 1e-3;
      EXPECT_NEAR(step, DepthStepM(Intrinsics{}, c, *it * 1e-3), 0.0015);
    }
  }
  EXPECT_NEAR(DepthStepM(Intrinsics{}, c, 2.0), 0.0117, 0.0002);
}

struct Stats {
  double mean = 0, sd = 0;
  int64_t count = 0;
};

Stats ErrorStats(const std::vector<uint16_t>& out, const std::vector<uint16_t>& truth) {
  double sum = 0, sum2 = 0;
  Stats s;
  for (size_t i = 0; i < out.size(); ++i) {
    if (!out[i] || !truth[i]) continue;
    const double e = (static_cast<double>(out[i]) - truth[i]) * 1e-3;
    sum += e;
    sum2 += e * e;
    ++s.count;
  }
  s.mean = sum / s.count;
  s.sd = std::sqrt(sum2 / s.count - s.mean * s.mean);
  return s;
}

// The measured standard deviation on a fronto-parallel wall (all 307,200 pixels, so the
// sampling error of the estimate is 0.13 %) against PredictedDepthSigmaM, both with
// quantisation switched off (noise on the disparity, the mm rounding of the output) and
// with it on (plus the 1/8 px quantisation, treated as uniform error).
TEST(SensorModel, AxialNoiseMatchesThePredictedSigmaAt1To3Metres) {
  SensorModelConfig noise_only = Only(&SensorModelConfig::axial_noise_enabled);
  SensorModelConfig with_quantisation = noise_only;
  with_quantisation.quantisation_enabled = true;
  for (double z : {1.0, 2.0, 3.0}) {
    const Image im = Render(FrontCamera(), {Wall(z)});
    for (const SensorModelConfig* c : {&noise_only, &with_quantisation}) {
      const auto out = ApplySensorModel(Intrinsics{}, im.view(), *c, 11);
      const Stats s = ErrorStats(out, im.depth);
      const double predicted = PredictedDepthSigmaM(Intrinsics{}, *c, z);
      const DepthError exact = ExpectedDepthError(Intrinsics{}, *c, z);
      std::printf("z = %.0f m, quantisation %s: measured sd %.2f mm, mean %+.2f mm; first-order sd %.2f mm; "
                  "exact sd %.2f mm, mean %+.2f mm\n",
                  z, c->quantisation_enabled ? "on " : "off", s.sd * 1e3, s.mean * 1e3, predicted * 1e3,
                  exact.sigma_m * 1e3, exact.mean_m * 1e3);
      EXPECT_EQ(s.count, 640 * 480);
      EXPECT_NEAR(s.sd / predicted, 1.0, 0.10) << "z = " << z;
      EXPECT_NEAR(s.sd / exact.sigma_m, 1.0, 0.02) << "z = " << z;
      EXPECT_NEAR(s.mean, exact.mean_m, 0.05 * exact.sigma_m) << "z = " << z;
    }
  }
  // The literature figures the defaults are chosen to meet (Nguyen et al. 2012, about 4 cm at
  // 5 m from Khoshelham & Elberink 2012).
  const SensorModelConfig d;
  EXPECT_NEAR(PredictedDepthSigmaM(Intrinsics{}, d, 2.0), 0.0061, 0.0005);
  EXPECT_NEAR(PredictedDepthSigmaM(Intrinsics{}, d, 5.0), 0.040, 0.004);
}

TEST(SensorModel, RangeLimitsDropNearAndFarReadings) {
  const SensorModelConfig c = Only(&SensorModelConfig::range_enabled);
  auto valid = [&](double z) {
    const Image im = Render(FrontCamera(), {Wall(z)});
    const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 3);
    int64_t n = 0;
    for (auto v : out) n += v > 0;
    return n;
  };
  EXPECT_EQ(valid(0.6), 0);
  EXPECT_EQ(valid(0.81), 640 * 480);
  EXPECT_EQ(valid(3.99), 640 * 480);
  EXPECT_EQ(valid(4.5), 0);
  // A slanted wall is cut at exactly the limits.
  const Image im = Render(FrontCamera(), {Solid::Plane({0, 2.0, 0}, Eigen::Vector3d(-1.5, -1, 0).normalized(), 1)});
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 3);
  int64_t cut = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    const bool inside = im.depth[i] >= 800 && im.depth[i] <= 4000;
    EXPECT_EQ(out[i] > 0, inside) << im.depth[i];
    cut += im.depth[i] && !inside;
  }
  EXPECT_GT(cut, 1000);
}

// Count of zero pixels in row `row` directly left and right of the box's image.
struct Strips {
  int left = 0, right = 0;
};
Strips HoleStrips(const std::vector<uint16_t>& out, const Image& im, int row) {
  Strips s;
  int first = -1, last = -1;
  for (int col = 0; col < 640; ++col) {
    if (im.ids[row * 640 + col] == 2) {
      if (first < 0) first = col;
      last = col;
    }
  }
  for (int col = first - 1; col >= 0 && out[row * 640 + col] == 0; --col) ++s.left;
  for (int col = last + 1; col < 640 && out[row * 640 + col] == 0; ++col) ++s.right;
  return s;
}

TEST(SensorModel, ShadowStripLiesOnTheFarSideFromTheProjectorWithThePredictedWidth) {
  const double z_near = 1.5, z_far = 3.0;
  const Image im = Render(FrontCamera(), {Wall(z_far), BoxAt(z_near)});
  for (int side : {+1, -1}) {
    SensorModelConfig c = Only(&SensorModelConfig::shadow_enabled);
    c.projector_side = side;
    const double predicted = FocalBaseline(c) * (1 / z_near - 1 / z_far);  // 14.3 px
    const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 5);
    double sum = 0;
    int rows = 0;
    for (int row = 180; row <= 300; row += 4) {
      const Strips s = HoleStrips(out, im, row);
      // Projector at +x (right) casts the shadow to the left of the box, and vice versa.
      const int shadow = side > 0 ? s.left : s.right;
      const int other = side > 0 ? s.right : s.left;
      EXPECT_EQ(other, 0) << "row " << row << " side " << side;
      EXPECT_NEAR(shadow, predicted, 1.0) << "row " << row << " side " << side;
      sum += shadow;
      ++rows;
    }
    std::printf("projector side %+d: shadow strip %.2f px, predicted %.2f px\n", side, sum / rows, predicted);
    // The box itself is fully lit.
    for (size_t i = 0; i < out.size(); ++i) {
      if (im.ids[i] == 2) ASSERT_EQ(out[i], im.depth[i]);
    }
  }
}

// The shadow test against ray casting from the projector itself: a pixel is shadowed when
// the segment from the projector to its surface point hits the scene first.
TEST(SensorModel, ShadowMatchesRayCastingFromTheProjector) {
  const Sensor cam = FrontCamera();
  const std::vector<Solid> solids = {Wall(3.2), Solid::Plane({0, 0, 0}, {0, 0, 1}, 4), BoxAt(1.4),
                                     Solid::Sphere({-0.9, 2.2, 1.1}, 0.25, 3),
                                     Solid::Cylinder({0.9, 1.8, 0.0}, {0.9, 1.8, 1.6}, 0.12, 5)};
  const Image im = Render(cam, solids);
  const AnalyticScene scene{solids};
  SensorModelConfig c = Only(&SensorModelConfig::shadow_enabled);
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 5);
  const Eigen::Matrix3d r = cam.world_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d projector = cam.CameraCentreWorld() + r.col(0) * c.baseline_m * c.projector_side;
  int64_t shadowed = 0, disagree = 0;
  for (int row = 0; row < 480; ++row) {
    for (int col = 0; col < 640; ++col) {
      const size_t i = row * 640 + col;
      if (!im.depth[i]) continue;
      const double z = im.depth[i] * 1e-3;
      const Eigen::Vector3d x =
          cam.world_from_camera.block<3, 1>(0, 3) + r * Eigen::Vector3d((col - 319.5) / 570.3 * z, (row - 239.5) / 570.3 * z, z);
      uint8_t id = 0;
      const double t = scene.FirstHit(projector, x - projector, &id);
      const bool truth = t < 1.0 - 0.01 / (x - projector).norm();  // blocked more than 1 cm before x
      shadowed += truth;
      disagree += truth != (out[i] == 0);
    }
  }
  std::printf("ray-cast shadow pixels %lld, disagreeing %lld\n", static_cast<long long>(shadowed),
              static_cast<long long>(disagree));
  EXPECT_GT(shadowed, 3000);
  // Only boundary pixels (about one per shadow boundary per row) may disagree.
  EXPECT_LT(disagree, shadowed / 10);
}

TEST(SensorModel, EdgeHolesFallOnTheFarSideOfJumps) {
  const Image im = Render(FrontCamera(), {Wall(3.0), BoxAt(1.5)});
  SensorModelConfig c = Only(&SensorModelConfig::edge_holes_enabled);
  c.edge_hole_probability = 1.0;
  c.edge_hole_width_px = 2;
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 5);
  for (int row = 140; row <= 340; row += 10) {
    const Strips s = HoleStrips(out, im, row);
    EXPECT_EQ(s.left, 2);
    EXPECT_EQ(s.right, 2);
  }
  for (size_t i = 0; i < out.size(); ++i) {
    if (im.ids[i] == 2) ASSERT_EQ(out[i], im.depth[i]);  // the near side keeps its pixels
  }
  c.edge_hole_probability = 0.5;
  const auto half = ApplySensorModel(Intrinsics{}, im.view(), c, 5);
  int64_t holes = 0, candidates = 0;
  for (int row = 130; row <= 350; ++row) {
    for (int col = 0; col < 640; ++col) {
      if (out[row * 640 + col] == 0 && im.depth[row * 640 + col]) {  // a hole at p = 1
        ++candidates;
        holes += half[row * 640 + col] == 0;
      }
    }
  }
  EXPECT_NEAR(static_cast<double>(holes) / candidates, 0.5, 0.08);
}

TEST(SensorModel, LateralNoiseJittersOnlyEdges) {
  const Image im = Render(FrontCamera(), {Wall(3.0), BoxAt(1.5)});
  const SensorModelConfig c = Only(&SensorModelConfig::lateral_noise_enabled);
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 9);
  const int radius = 2;  // ceil(2 * 0.8)
  int64_t changed = 0;
  for (int row = 0; row < 480; ++row) {
    for (int col = 0; col < 640; ++col) {
      const size_t i = row * 640 + col;
      if (out[i] == im.depth[i]) continue;
      ++changed;
      // A changed pixel took a depth from its neighbourhood of the other surface.
      bool found = false;
      for (int dr = -radius; dr <= radius; ++dr) {
        for (int dc = -radius; dc <= radius; ++dc) {
          const int rr = row + dr, cc = col + dc;
          if (rr >= 0 && rr < 480 && cc >= 0 && cc < 640 && im.depth[rr * 640 + cc] == out[i] &&
              im.ids[rr * 640 + cc] != im.ids[i]) {
            found = true;
          }
        }
      }
      ASSERT_TRUE(found) << row << "," << col;
    }
  }
  // About 30 % of the pixels on either side of the box's edges (4 x 229 px long).
  std::printf("lateral noise changed %lld pixels\n", static_cast<long long>(changed));
  // P(round(0.8 N) >= 1) = 0.27 for a pixel next to the edge, 0.03 two pixels away.
  EXPECT_GT(changed, 4 * 229 * 2 * 0.2);
  EXPECT_LT(changed, 4 * 229 * 2 * 0.4);
}

TEST(SensorModel, GrazingFloorLosesPixelsAndAFrontalWallDoesNot) {
  Sensor cam;
  cam.name = "low";
  cam.world_from_camera = LookAt({0, 0, 0.5}, {0, 3, 0.1});
  const Image im = Render(cam, {Wall(3.5, 1), Solid::Plane({0, 0, 0}, {0, 0, 1}, 4)});
  const SensorModelConfig c = Only(&SensorModelConfig::grazing_enabled);
  const auto out = ApplySensorModel(Intrinsics{}, im.view(), c, 13);
  const Eigen::Matrix3d r = cam.world_from_camera.block<3, 3>(0, 0);
  int64_t wall = 0, wall_dropped = 0, floor = 0, floor_dropped = 0, ramp = 0, ramp_dropped = 0;
  double ramp_expected = 0;
  for (int row = 1; row < 479; ++row) {
    for (int col = 1; col < 639; ++col) {
      const size_t i = row * 640 + col;
      bool interior = true;  // away from the crease between floor and wall
      for (int dr = -2; dr <= 2; ++dr) {
        const int rr = std::clamp(row + dr, 0, 479);
        interior &= im.ids[rr * 640 + col] == im.ids[i];
      }
      if (!interior || !im.depth[i]) continue;
      const bool dropped = out[i] == 0;
      if (im.ids[i] == 1) {
        ++wall;
        wall_dropped += dropped;
        continue;
      }
      const Eigen::Vector3d ray = r * Eigen::Vector3d((col - 319.5) / 570.3, (row - 239.5) / 570.3, 1);
      const double angle = std::acos(std::fabs(ray.z()) / ray.norm()) * 180 / M_PI;
      ++floor;
      floor_dropped += dropped;
      if (angle < c.grazing_start_deg - 1) EXPECT_FALSE(dropped) << "angle " << angle;
      if (angle > c.grazing_full_deg + 1) EXPECT_TRUE(dropped) << "angle " << angle;
      if (angle > c.grazing_start_deg + 1 && angle < c.grazing_full_deg - 1) {
        ++ramp;
        ramp_dropped += dropped;
        ramp_expected += (angle - c.grazing_start_deg) / (c.grazing_full_deg - c.grazing_start_deg);
      }
    }
  }
  std::printf("grazing: wall %lld/%lld dropped, floor %lld/%lld, ramp %lld/%lld (expected %.0f)\n",
              static_cast<long long>(wall_dropped), static_cast<long long>(wall),
              static_cast<long long>(floor_dropped), static_cast<long long>(floor),
              static_cast<long long>(ramp_dropped), static_cast<long long>(ramp), ramp_expected);
  EXPECT_GT(wall, 50000);
  EXPECT_EQ(wall_dropped, 0);
  EXPECT_GT(floor_dropped, floor / 5);
  EXPECT_GT(ramp, 1000);
  EXPECT_NEAR(static_cast<double>(ramp_dropped) / ramp_expected, 1.0, 0.1);
}

std::vector<Solid> PeopleRoom() {
  auto solids = testing::Room();
  solids.push_back(Solid::Box({0.3, 0.2, 0.42}, {0.08, 0.16, 0.42}, Eigen::Matrix3d::Identity(), 1));
  solids.push_back(Solid::Cylinder({0.3, 0.2, 0.84}, {0.3, 0.2, 1.45}, 0.16, 1));
  solids.push_back(Solid::Sphere({0.3, 0.2, 1.58}, 0.11, 1));
  solids.push_back(Solid::Cylinder({-0.5, -0.3, 0.0}, {-0.5, -0.3, 1.7}, 0.15, 2));
  return solids;
}

TEST(SensorModel, DeterministicForASeedWhateverTheThreadCount) {
  const Rig rig = testing::RingRig(1);
  const Image im = Render(rig.sensors[0], PeopleRoom());
  const SensorModelConfig c;
  const auto a = ApplySensorModel(Intrinsics{}, im.view(), c, 42);
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const auto b = ApplySensorModel(Intrinsics{}, im.view(), c, 42);
  omp_set_num_threads(3);
  const auto b3 = ApplySensorModel(Intrinsics{}, im.view(), c, 42);
  omp_set_num_threads(threads);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, b3);
  const auto other = ApplySensorModel(Intrinsics{}, im.view(), c, 43);
  EXPECT_NE(a, other);
  // The default model keeps most of the room within its range and changes most readings a
  // little (the far walls, 5-6 m away, are beyond max_range_m).
  int64_t valid = 0, clean = 0, moved = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    clean += im.depth[i] >= 800 && im.depth[i] <= 4000;
    valid += a[i] > 0;
    moved += a[i] > 0 && a[i] != im.depth[i];
  }
  std::printf("default model: %lld of %lld clean pixels in range read, %lld changed\n", static_cast<long long>(valid),
              static_cast<long long>(clean), static_cast<long long>(moved));
  EXPECT_GT(valid, clean * 0.7);
  EXPECT_GT(moved, valid / 2);
}

TEST(SensorModel, InterferenceDropsOnlyInsideTheOverlapMask) {
  const Rig rig = testing::RingRig(3);
  std::vector<Image> images;
  std::vector<DepthView> views;
  for (const Sensor& s : rig.sensors) images.push_back(Render(s, PeopleRoom()));
  for (const Image& im : images) views.push_back(im.view());
  const std::vector<uint8_t> mask = OverlapMask(rig, 0, views);
  int64_t overlap = 0;
  for (auto m : mask) overlap += m;
  EXPECT_GT(overlap, 10000);       // the floor and the people in the middle
  EXPECT_LT(overlap, 640 * 480);   // not the wall behind the sensor's own back
  SensorModelConfig c = Only(&SensorModelConfig::interference_enabled);
  EXPECT_THROW(ApplySensorModel(Intrinsics{}, views[0], c, 1), std::invalid_argument);
  c.interference_dropout = 0.3;
  const LabelView m{mask.data(), 640, 480};
  const auto out = ApplySensorModel(Intrinsics{}, views[0], c, 1, &m);
  int64_t dropped = 0;
  for (size_t i = 0; i < out.size(); ++i) {
    if (!mask[i]) ASSERT_EQ(out[i], images[0].depth[i]);
    dropped += mask[i] && images[0].depth[i] && !out[i];
  }
  EXPECT_NEAR(static_cast<double>(dropped) / overlap, 0.3, 0.02);
}

TEST(SensorModel, ConfigValidationNamesTheField) {
  auto message = [](const SensorModelConfig& c) {
    try {
      c.Validate();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SensorModelConfig c;
  c.min_range_m = -1;
  EXPECT_NE(message(c).find("sensor_model.min_range_m"), std::string::npos) << message(c);
  c = {};
  c.max_range_m = 0.5;
  EXPECT_NE(message(c).find("sensor_model.max_range_m"), std::string::npos) << message(c);
  c = {};
  c.projector_side = 0;
  EXPECT_NE(message(c).find("sensor_model.projector_side"), std::string::npos) << message(c);
  c = {};
  c.sigma_disparity_px = NAN;
  EXPECT_NE(message(c).find("sensor_model.sigma_disparity_px"), std::string::npos) << message(c);
  c = {};
  c.edge_hole_probability = 1.5;
  EXPECT_NE(message(c).find("sensor_model.edge_hole_probability"), std::string::npos) << message(c);
  c = {};
  c.grazing_full_deg = 60;
  EXPECT_NE(message(c).find("sensor_model.grazing_full_deg"), std::string::npos) << message(c);
  c = {};
  c.subpixel_steps = 0;
  EXPECT_NE(message(c).find("sensor_model.subpixel_steps"), std::string::npos) << message(c);
  EXPECT_EQ(message(SensorModelConfig{}), "no error");

  // ApplySensorModel validates too, and checks the image size.
  const std::vector<uint16_t> small(100, 1000);
  EXPECT_THROW(ApplySensorModel(Intrinsics{}, {small.data(), 10, 10}, SensorModelConfig{}, 1), std::invalid_argument);
}

TEST(SensorModel, JsonRoundTripAndErrors) {
  SensorModelConfig c;
  c.baseline_m = 0.08;
  c.projector_side = -1;
  c.grazing_enabled = false;
  c.subpixel_steps = 4;
  c.sigma_disparity_px = 0.1;
  const SensorModelConfig back = SensorModelConfig::FromJson(c.ToJson());
  EXPECT_TRUE(back == c);
  EXPECT_FALSE(back == SensorModelConfig{});
  // Missing keys keep their defaults.
  EXPECT_TRUE(SensorModelConfig::FromJson("{}") == SensorModelConfig{});
  EXPECT_EQ(SensorModelConfig::FromJson(R"({"max_range_m": 3.5})").max_range_m, 3.5);
  auto error = [](const std::string& text) {
    try {
      SensorModelConfig::FromJson(text);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error(R"({"max_rnage_m": 3.5})").find("sensor_model.max_rnage_m: unknown key"), std::string::npos);
  EXPECT_NE(error(R"({"shadow_enabled": 1})").find("sensor_model.shadow_enabled"), std::string::npos);
  EXPECT_NE(error(R"({"subpixel_steps": 8.5})").find("sensor_model.subpixel_steps"), std::string::npos);
  EXPECT_NE(error(R"({"min_range_m": "near"})").find("sensor_model.min_range_m"), std::string::npos);
  EXPECT_NE(error(R"({"min_range_m": 5})").find("sensor_model.max_range_m"), std::string::npos);
  EXPECT_NE(error("[1, 2]").find("sensor_model"), std::string::npos);
  EXPECT_NE(error("{").find("not valid JSON"), std::string::npos);
}

}  // namespace
}  // namespace voxmocap
