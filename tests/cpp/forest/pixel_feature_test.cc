// The depth-pixel feature (Shotton et al.): background and off-image probes, depth
// invariance on a rendered person-like object, and the shared trainer on it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/forest/pixel_feature.h"
#include "voxmocap/forest/pixel_predict.h"
#include "voxmocap/forest/trainer.h"
#include "voxmocap/render/analytic_scene.h"

namespace voxmocap::forest {
namespace {

TEST(PixelFeature, BackgroundAndOffImageProbesReadTheConstant) {
  const int W = 20, H = 10;
  std::vector<uint16_t> depth(W * H, 2000);
  std::vector<uint8_t> mask(W * H, 0);
  for (int r = 2; r < 8; ++r) {
    for (int c = 5; c < 15; ++c) mask[r * W + c] = 1;
  }
  depth[3 * W + 12] = 0;  // a hole on the person
  const PixelImageView im{depth.data(), mask.data(), W, H};
  const float bg = 10.0f;
  // At 2 m an offset of 2 px m is one pixel.
  auto f = [&](float ux, float uy, float vx, float vy) {
    const float p[4] = {ux, uy, vx, vy};
    return PixelFeature(im, 10, 5, p, bg);
  };
  EXPECT_FLOAT_EQ(f(0, 0, 0, 0), 0.0f);
  EXPECT_FLOAT_EQ(f(200, 0, 0, 0), bg - 2.0f);    // off the image to the right
  EXPECT_FLOAT_EQ(f(0, -200, 0, 0), bg - 2.0f);   // off the top
  EXPECT_FLOAT_EQ(f(-12, 0, 0, 0), bg - 2.0f);    // col 4: background, inside the image
  EXPECT_FLOAT_EQ(f(4, -4, 0, 0), bg - 2.0f);     // (12, 3): on the mask but no reading
  EXPECT_FLOAT_EQ(f(8, 0, 0, 0), 0.0f);           // col 14: still the person
  EXPECT_FLOAT_EQ(f(0, 0, -200, 0), 2.0f - bg);
  EXPECT_FLOAT_EQ(f(200, 0, -200, 0), 0.0f);      // both off: constant - constant
}

// A person-like object of analytic solids centred on the optical axis at `z` metres, small
// enough (about 0.9 m tall) to stay inside the image at 1.5 m.
AnalyticScene Person(double z) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  return AnalyticScene{{Solid::Sphere({0, -0.36, z}, 0.07, 1), Solid::Box({0, -0.1, z + 0.04}, {0.11, 0.18, 0.07}, I, 2),
                        Solid::Cylinder({-0.15, -0.25, z}, {-0.22, 0.02, z - 0.08}, 0.035, 3),
                        Solid::Cylinder({0.15, -0.25, z}, {0.2, 0.05, z}, 0.035, 4),
                        Solid::Cylinder({-0.06, 0.08, z + 0.02}, {-0.08, 0.42, z}, 0.045, 5),
                        Solid::Cylinder({0.06, 0.08, z + 0.02}, {0.1, 0.42, z + 0.06}, 0.045, 6)}};
}

TEST(PixelFeature, IsDepthInvariant) {
  Sensor sensor;  // identity pose: the camera frame is the world frame
  sensor.intrinsics = Intrinsics::XtionDefault();
  const int W = sensor.intrinsics.width, H = sensor.intrinsics.height;
  std::vector<uint16_t> d_near, d_far;
  std::vector<uint8_t> id_near, id_far;
  Person(1.5).Render(sensor, 10.0, &d_near, &id_near);
  Person(3.0).Render(sensor, 10.0, &d_far, &id_far);
  const PixelImageView near{d_near.data(), id_near.data(), W, H}, far{d_far.data(), id_far.data(), W, H};
  SplitMix64 rng(3);
  std::vector<std::array<float, 4>> offsets;
  for (int k = 0; k < 40; ++k) {
    std::array<float, 4> o;
    for (float& v : o) v = static_cast<float>(rng.Between(-200, 200));
    offsets.push_back(o);
  }
  // A probe on the background reads the constant, so such a feature is constant - d(x), which
  // does depend on the depth; but it is beyond every candidate threshold (|t| <= 1 m), so it
  // falls in the same extreme bin at any depth. Compared after clipping to that range.
  const float clip = static_cast<float>(PixelFeatureConfig{}.max_threshold_scale_m) + 0.01f;
  auto c = [clip](float v) { return std::clamp(v, -clip, clip); };
  // Pixels of the far image, and where the same surface point lies in the near one.
  std::vector<double> diff, diff_raw;
  for (int row = 0; row < H; row += 3) {
    for (int col = 0; col < W; col += 3) {
      if (!far.Foreground(col, row)) continue;
      const Eigen::Vector3d p = BackProjectPixel(sensor, col, row, d_far[row * W + col]) - Eigen::Vector3d(0, 0, 1.5);
      const Eigen::Vector2d q = sensor.intrinsics.Project(p);
      const int c2 = static_cast<int>(std::lround(q.x())), r2 = static_cast<int>(std::lround(q.y()));
      if (!near.Foreground(c2, r2) || id_near[r2 * W + c2] != id_far[row * W + col]) continue;
      for (const auto& o : offsets) {
        diff.push_back(std::fabs(c(PixelFeature(near, c2, r2, o.data(), 10.0f)) - c(PixelFeature(far, col, row, o.data(), 10.0f))));
        // The same probes without the depth normalisation (offsets in pixels, as if d = 1 m):
        // not invariant, which shows that the test can fail.
        const float a_near = ProbeDepth(near, c2 + int(o[0] / 8), r2 + int(o[1] / 8), 10.0f) -
                             ProbeDepth(near, c2 + int(o[2] / 8), r2 + int(o[3] / 8), 10.0f);
        const float a_far = ProbeDepth(far, col + int(o[0] / 8), row + int(o[1] / 8), 10.0f) -
                            ProbeDepth(far, col + int(o[2] / 8), row + int(o[3] / 8), 10.0f);
        diff_raw.push_back(std::fabs(c(a_near) - c(a_far)));
      }
    }
  }
  ASSERT_GT(diff.size(), 10000u);
  auto share_below = [](const std::vector<double>& v, double t) {
    return static_cast<double>(std::count_if(v.begin(), v.end(), [t](double x) { return x < t; })) / v.size();
  };
  // Up to quantisation: mm depths, probes rounded to the pixel (a probe near a silhouette
  // edge may land on the other side of it), and the object's own relief under perspective.
  EXPECT_GT(share_below(diff, 0.01), 0.93);
  EXPECT_GT(share_below(diff, 0.05), 0.95);
  EXPECT_LT(share_below(diff_raw, 0.05), 0.85);
}

TEST(PixelFeature, TheSharedTrainerLearnsTheRenderedObject) {
  Sensor sensor;
  sensor.intrinsics = Intrinsics::XtionDefault();
  const int W = sensor.intrinsics.width, H = sensor.intrinsics.height;
  std::vector<std::vector<uint16_t>> depths(3);
  std::vector<std::vector<uint8_t>> ids(3);
  std::vector<std::vector<int32_t>> pixels(3);
  std::vector<std::vector<uint8_t>> labels(3);
  std::vector<PixelTrainingImage> images;
  const double zs[3] = {1.6, 2.4, 3.2};
  for (int i = 0; i < 3; ++i) {
    Person(zs[i]).Render(sensor, 10.0, &depths[i], &ids[i]);
    for (int r = 0; r < H; r += 2) {
      for (int c = 0; c < W; c += 2) {
        if (ids[i][r * W + c] != 0) {
          pixels[i].insert(pixels[i].end(), {c, r});
          labels[i].push_back(ids[i][r * W + c]);
        }
      }
    }
  }
  for (int i = 0; i < 3; ++i) {
    images.push_back({{depths[i].data(), ids[i].data(), W, H}, pixels[i].data(), labels[i].data(),
                      static_cast<int64_t>(labels[i].size())});
  }
  TrainConfig c;
  c.num_trees = 2;
  c.max_depth = 10;
  c.num_candidates = 60;
  c.num_classes = 7;
  c.subsample_fraction = 0.5;
  c.test_family = TestFamily::kSubset;  // refused for an ordered kind: forced to threshold
  PixelFeatureConfig pc;
  const Forest f = TrainPixelForest({images[0], images[2]}, c, pc);
  EXPECT_EQ(f.feature_kind, FeatureKind::kDepthPixel);
  EXPECT_EQ(f.params_per_node, kPixelParamsPerNode);
  for (const Tree& t : f.trees) {
    for (const Node& n : t.nodes) {
      if (n.leaf < 0) EXPECT_EQ(n.test, static_cast<uint8_t>(TestFamily::kThreshold));
    }
  }
  // Deterministic, whatever the thread count.
  TrainConfig c1 = c;
  c1.num_threads = 1;
  EXPECT_EQ(SerializeForest(f), SerializeForest(TrainPixelForest({images[0], images[2]}, c1, pc)));
  // Held-out depth (2.4 m, between the training ones): most pixels right.
  PixelForestPredictor p(f);
  const int64_t n = static_cast<int64_t>(labels[1].size());
  std::vector<float> post(n * 7);
  std::vector<uint8_t> out(n);
  p.Predict(images[1].image, pixels[1].data(), n, post.data(), out.data());
  int64_t right = 0;
  for (int64_t i = 0; i < n; ++i) right += out[i] == labels[1][i];
  EXPECT_GT(static_cast<double>(right) / n, 0.85);
  // The file round trip keeps the kind and its fields.
  const std::vector<uint8_t> bytes = SerializeForest(f);
  const Forest g = DeserializeForest(bytes.data(), bytes.size());
  EXPECT_EQ(g.feature_kind, FeatureKind::kDepthPixel);
  EXPECT_EQ(g.pixel_max_offset_px_m, pc.max_offset_px_m);
  EXPECT_EQ(g.pixel_background_m, pc.background_m);
  EXPECT_EQ(SerializeForest(g), bytes);
}

TEST(PixelFeature, ChecksItsTrainingImages) {
  std::vector<uint16_t> depth(4, 1000);
  std::vector<uint8_t> mask{1, 1, 0, 1};
  std::vector<int32_t> px{0, 1};  // (0, 1): index 2, not on the mask
  std::vector<uint8_t> lab{1};
  const PixelTrainingImage im{{depth.data(), mask.data(), 2, 2}, px.data(), lab.data(), 1};
  TrainConfig c;
  EXPECT_THROW(TrainPixelForest({im}, c, {}), std::invalid_argument);
  EXPECT_THROW(TrainPixelForest({}, c, {}), std::invalid_argument);
  PixelFeatureConfig bad;
  bad.max_offset_px_m = -1;
  px = {0, 0};
  EXPECT_THROW(TrainPixelForest({im}, c, bad), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::forest
