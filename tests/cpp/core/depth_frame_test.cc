#include "voxmocap/core/depth_frame.h"

#include <gtest/gtest.h>

#include "test_scenes.h"

namespace voxmocap {
namespace {

TEST(DepthFrame, JsonRoundTripIsExact) {
  DepthFrame f;
  f.sensor = "xtion1";
  f.timestamp_us = 1234567890123;
  f.width = 7;
  f.height = 3;
  for (int i = 0; i < 21; ++i) f.depth_mm.push_back(static_cast<uint16_t>(i * 3121));
  const DepthFrame back = DepthFrame::FromJson(f.ToJson());
  EXPECT_EQ(back.sensor, f.sensor);
  EXPECT_EQ(back.timestamp_us, f.timestamp_us);
  EXPECT_EQ(back.width, 7);
  EXPECT_EQ(back.height, 3);
  EXPECT_EQ(back.depth_mm, f.depth_mm);
}

TEST(DepthFrame, RejectsWrongPixelCount) {
  DepthFrame f;
  f.sensor = "a";
  f.width = 4;
  f.height = 2;
  f.depth_mm.assign(8, 100);
  std::string text = f.ToJson();
  text.replace(text.find("\"width\":4"), 9, "\"width\":5");
  EXPECT_THROW(DepthFrame::FromJson(text), std::invalid_argument);
  f.depth_mm.pop_back();
  EXPECT_THROW(f.Validate(), std::invalid_argument);
}

TEST(DepthFrame, BackProjectionLandsWhereProjectionCameFrom) {
  Rig rig = testing::RingRig(1);
  rig.sensors[0].intrinsics.distortion = {0.04, -0.1, 0.001, 0.0005, 0.0};
  const Sensor& s = rig.sensors[0];
  const Eigen::Vector3d p = BackProjectPixel(s, 100.0, 400.0, 2345.0);
  const Eigen::Vector4d pc = s.CameraFromWorld() * p.homogeneous();
  EXPECT_NEAR(pc.z(), 2.345, 1e-12);
  const Eigen::Vector2d uv = s.intrinsics.Project(pc.head<3>());
  EXPECT_NEAR(uv.x(), 100.0, 1e-6);
  EXPECT_NEAR(uv.y(), 400.0, 1e-6);
}

TEST(DepthFrame, BackProjectSkipsHolesAndOtherLabels) {
  const Rig rig = testing::RingRig(1);
  std::vector<uint16_t> depth(640 * 480, 0);
  std::vector<uint8_t> labels(640 * 480, 0);
  depth[10] = 1000;
  depth[20] = 1500;
  labels[20] = 2;
  depth[30] = 0;
  labels[30] = 2;  // a labelled hole has no point
  const DepthView dv{depth.data(), 640, 480};
  const LabelView lv{labels.data(), 640, 480};
  EXPECT_EQ(BackProject(rig.sensors[0], dv).size(), 2u);
  EXPECT_EQ(BackProject(rig.sensors[0], dv, &lv, 2).size(), 1u);
  const DepthView wrong{depth.data(), 320, 960};
  EXPECT_THROW(BackProject(rig.sensors[0], wrong), std::invalid_argument);
}

// With labels, exactly the pixels of that label with a reading, in row-major order, on an
// image of odd width; a label no byte can hold (256, -1) matches nothing.
TEST(DepthFrame, BackProjectWithLabelsVisitsThoseLabelsPixelsInOrder) {
  Rig rig = testing::RingRig(1);
  Intrinsics& k = rig.sensors[0].intrinsics;
  k.width = 83;
  k.height = 7;
  const int n = k.width * k.height;
  std::vector<uint16_t> depth(n);
  std::vector<uint8_t> labels(n);
  for (int i = 0; i < n; ++i) {
    depth[i] = i % 5 == 0 ? 0 : static_cast<uint16_t>(900 + i);
    labels[i] = static_cast<uint8_t>((i * 7 + i / 11) % 4 == 0 ? 3 : (i % 9 == 0 ? 255 : 1));
  }
  const DepthView dv{depth.data(), k.width, k.height};
  const LabelView lv{labels.data(), k.width, k.height};
  for (int label : {3, 255, 1, 0, 256, -1}) {
    std::vector<Eigen::Vector3d> expected;
    for (int i = 0; i < n; ++i) {
      if (depth[i] == 0 || labels[i] != label) continue;
      expected.push_back(BackProjectPixel(rig.sensors[0], i % k.width, i / k.width, depth[i]));
    }
    const std::vector<Eigen::Vector3f> got = BackProject(rig.sensors[0], dv, &lv, label);
    ASSERT_EQ(got.size(), expected.size()) << "label " << label;
    for (size_t j = 0; j < got.size(); ++j) EXPECT_LT((got[j].cast<double>() - expected[j]).norm(), 1e-5) << j;
  }
}

// The box grown band by band holds exactly BackProject's points: the same floats, in any
// split of the rows, with and without distortion and labels.
TEST(DepthFrame, BackProjectedBoxIsThePointsBox) {
  Rig rig = testing::RingRig(1);
  std::vector<uint16_t> depth(640 * 480, 0);
  std::vector<uint8_t> labels(640 * 480, 0);
  for (int i = 0; i < 640 * 480; i += 37) {
    depth[i] = static_cast<uint16_t>(800 + (static_cast<int64_t>(i) * 7919) % 4000);
    labels[i] = static_cast<uint8_t>(i % 3);
  }
  const DepthView dv{depth.data(), 640, 480};
  const LabelView lv{labels.data(), 640, 480};
  for (bool distorted : {false, true}) {
    if (distorted) rig.sensors[0].intrinsics.distortion = {0.04, -0.1, 0.001, 0.0005, 0.0};
    for (const LabelView* l : {static_cast<const LabelView*>(nullptr), &lv}) {
      const std::vector<Eigen::Vector3f> points = BackProject(rig.sensors[0], dv, l, 1);
      Eigen::Vector3f lo = points[0], hi = points[0];
      for (const Eigen::Vector3f& p : points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
      Eigen::Vector3f box_lo = Eigen::Vector3f::Constant(1e30f), box_hi = -box_lo;
      int64_t count = 0;
      for (int band = 0; band < 3; ++band) {
        count += GrowBackProjectedBox(rig.sensors[0], dv, l, 1, 480 * band / 3, 480 * (band + 1) / 3, &box_lo, &box_hi);
      }
      EXPECT_EQ(count, static_cast<int64_t>(points.size()));
      EXPECT_EQ(box_lo, lo);
      EXPECT_EQ(box_hi, hi);
    }
  }
  Eigen::Vector3f lo, hi;
  EXPECT_THROW(GrowBackProjectedBox(rig.sensors[0], dv, nullptr, 0, 10, 481, &lo, &hi), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap
