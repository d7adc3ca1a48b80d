#include "voxmocap/core/rig.h"

#include <gtest/gtest.h>

#include <array>

#include <Eigen/Geometry>

#include "test_scenes.h"

namespace voxmocap {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    Rig::FromJson(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

std::string SensorJson(const std::string& name, const std::string& matrix) {
  return R"({"name":")" + name + R"(","width":640,"height":480,"fx":570.3,"fy":570.3,"cx":319.5,"cy":239.5,)" +
         R"("world_from_camera":)" + matrix + "}";
}
const char* kIdentity = "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]";

TEST(Rig, JsonRoundTripIsExact) {
  Rig rig = testing::RingRig(4);
  rig.sensors[2].intrinsics.distortion = {0.01, -0.02, 0.0, 0.001, 0.0};
  rig.sensors[1].time_offset_us = -1234;
  rig.sensors[3].device = "1d27/0601@2/7";
  const Rig back = Rig::FromJson(rig.ToJson());
  ASSERT_EQ(back.sensors.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(back.sensors[i].name, rig.sensors[i].name);
    EXPECT_EQ(back.sensors[i].intrinsics, rig.sensors[i].intrinsics);
    EXPECT_EQ(back.sensors[i].world_from_camera, rig.sensors[i].world_from_camera);
    EXPECT_EQ(back.sensors[i].time_offset_us, rig.sensors[i].time_offset_us);
    EXPECT_EQ(back.sensors[i].device, rig.sensors[i].device);
  }
  // Without a device the key is left out, so older readers see the rig they know.
  EXPECT_EQ(rig.ToJson().find("\"device\"", 0), rig.ToJson().rfind("\"device\""));
}

TEST(Rig, DeviceMustBeAString) {
  const std::string text = R"({"sensors":[)" + SensorJson("a", kIdentity).substr(0, SensorJson("a", kIdentity).size() - 1) +
                           R"(,"device":7}]})";
  EXPECT_NE(ErrorOf(text).find("rig.sensors[0].device: expected a serial or URI string"), std::string::npos)
      << ErrorOf(text);
}

TEST(Rig, CameraFromWorldInvertsWorldFromCamera) {
  const Rig rig = testing::RingRig(3);
  for (const auto& s : rig.sensors) {
    EXPECT_TRUE((s.CameraFromWorld() * s.world_from_camera).isIdentity(1e-12));
  }
}

// A point is in a sensor's view when it projects in front of it onto a pixel of its image,
// whatever lies there: the middle of the ring is in every view, points around it in 0-3.
TEST(Rig, SensorsWithInViewCountsTheImagesAPointFallsOn) {
  Rig rig = testing::RingRig(3);
  rig.sensors[1].intrinsics.distortion = {-0.05, 0.01, 0, 0, 0};
  EXPECT_EQ(rig.SensorsWithInView(Eigen::Vector3d(0, 0, 0.9)), 3);
  std::array<int, 4> counts{};
  for (double x = -3.5; x <= 3.5; x += 0.25) {
    for (double y = -3.5; y <= 3.5; y += 0.25) {
      for (double z : {0.0, 0.9, 2.4}) {
        const Eigen::Vector3d w(x, y, z);
        int n = 0;
        for (const Sensor& s : rig.sensors) {
          const Eigen::Vector4d p = s.CameraFromWorld() * w.homogeneous();
          bool in = p.z() > 0;
          if (in) {
            const Eigen::Vector2d uv = s.intrinsics.Project(p.head<3>());
            in = uv.x() >= -0.5 && uv.x() < s.intrinsics.width - 0.5 && uv.y() >= -0.5 &&
                 uv.y() < s.intrinsics.height - 0.5;
          }
          EXPECT_EQ(s.HasInView(w), in) << s.name << " at " << w.transpose();
          n += in;
        }
        ASSERT_EQ(rig.SensorsWithInView(w), n) << w.transpose();
        ++counts[n];
      }
    }
  }
  for (int n = 0; n <= 3; ++n) EXPECT_GT(counts[n], 10) << "too few points in " << n << " views";
}

TEST(Rig, RejectsMalformedInputNamingTheField) {
  EXPECT_NE(ErrorOf("{}").find("missing key 'sensors'"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[]})").find("at least one sensor"), std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[{"name":"a"}]})").find("rig.sensors[0]: missing key 'width'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + SensorJson("a", "[[1,0,0],[0,1,0],[0,0,1]]") + "]}")
                .find("rig.sensors[0].world_from_camera"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + SensorJson("a", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]") + "]}")
                .find("not a rigid transform"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + SensorJson("a", "[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]") + "]}")
                .find("reflection"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + SensorJson("a", "[[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,1,1]]") + "]}")
                .find("last row"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + SensorJson("a", kIdentity) + "," + SensorJson("a", kIdentity) + "]}")
                .find("rig.sensors[1].name: duplicate"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"format_version":7,"sensors":[)" + SensorJson("a", kIdentity) + "]}")
                .find("format_version"),
            std::string::npos);
  std::string zero_focal = SensorJson("a", kIdentity);
  zero_focal.replace(zero_focal.find("\"fx\":570.3"), 10, "\"fx\":0");
  EXPECT_NE(ErrorOf(R"({"sensors":[)" + zero_focal + "]}").find("rig.sensors[0].fx"), std::string::npos);
}

TEST(Rig, IndexOfNamesTheKnownSensors) {
  const Rig rig = testing::RingRig(2);
  EXPECT_EQ(rig.IndexOf("cam1"), 1);
  try {
    rig.IndexOf("cam7");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'cam0' 'cam1'"), std::string::npos);
  }
}

std::string RigOf(const std::string& sensor) { return R"({"sensors":[)" + sensor + "]}"; }

// nlohmann's get<int>() wrapped 2^32 + 640 to 640 and get<int64_t>() read 2^64 - 1 as -1.
TEST(Rig, IntegersOutOfRangeAreRefusedNotWrapped) {
  std::string s = SensorJson("a", kIdentity);
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string t = s;
    t.replace(t.find(from), from.size(), to);
    return RigOf(t);
  };
  EXPECT_NE(ErrorOf(with(R"("width":640)", R"("width":4294967936)")).find("width: 4294967936 is out of range"),
            std::string::npos)
      << ErrorOf(with(R"("width":640)", R"("width":4294967936)"));
  EXPECT_NE(ErrorOf(with(R"("height":480)", R"("height":-4294966816)")).find("out of range"), std::string::npos);
  EXPECT_NE(ErrorOf(with(R"("width":640)", R"("width":18446744073709551615)")).find("out of range"),
            std::string::npos);
  const std::string offset = R"("time_offset_us":18446744073709551615,"name")";
  const std::string e = ErrorOf(with(R"("name")", offset));
  EXPECT_NE(e.find("time_offset_us: must be within"), std::string::npos) << e;
  EXPECT_NE(ErrorOf(with(R"("name")", R"("time_offset_us":-9223372036854775808,"name")")).find("time_offset_us"),
            std::string::npos);
  EXPECT_EQ(ErrorOf(with(R"("name")", R"("time_offset_us":-3600000000,"name")")), "");
  Rig rig = testing::RingRig(2);
  rig.sensors[1].time_offset_us = kMaxTimeOffsetUs + 1;
  EXPECT_THROW(rig.Validate(), std::invalid_argument);
}

// Sensor names become folder names (depth/<sensor>/): "../x" made simulate write outside
// its output folder.
TEST(Rig, SensorNamesArePlainPathComponents) {
  for (const std::string bad : {"..", ".", "../up", "a/b", "/abs", "a\\\\b", "tab\\tthere"}) {
    const std::string e = ErrorOf(RigOf(SensorJson(bad, kIdentity)));
    EXPECT_NE(e.find("rig.sensors[0].name"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_EQ(ErrorOf(RigOf(SensorJson("kinect left.2", kIdentity))), "");
  EXPECT_NE(ErrorOf(RigOf(SensorJson(std::string(256, 'a'), kIdentity))).find("longer than 255"), std::string::npos);
  Rig rig = testing::RingRig(2);
  rig.sensors[0].name = "../../etc";
  EXPECT_THROW(rig.Validate(), std::invalid_argument);
}

// Found by fuzz_rig: a number beyond double's range made nlohmann throw out_of_range, which
// escaped the loader as neither std::invalid_argument nor std::runtime_error.
TEST(Rig, NumbersBeyondDoubleAreInvalidJsonNotAnEscapedException) {
  const std::string huge = "-0.67546318E" + std::string(120, '8');
  const std::string e = ErrorOf(RigOf(SensorJson("a", "[[" + huge + ",0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")));
  EXPECT_NE(e.find("rig: not valid JSON"), std::string::npos) << e;
  EXPECT_THROW(Intrinsics::FromJson(R"({"width":640,"height":480,"fx":1E999999,"fy":1,"cx":0,"cy":0})"),
               std::invalid_argument);
}

TEST(Rig, SensorCountIsBounded) {
  std::string list;
  for (int i = 0; i <= kMaxSensors; ++i) list += (i ? "," : "") + SensorJson("s" + std::to_string(i), kIdentity);
  EXPECT_NE(ErrorOf(RigOf(list)).find("at most " + std::to_string(kMaxSensors)), std::string::npos);
}

TEST(Rig, LoadOfMissingFileIsAnIoError) {
  EXPECT_THROW(Rig::Load("/nonexistent/rig.json"), std::runtime_error);
}

}  // namespace
}  // namespace voxmocap
