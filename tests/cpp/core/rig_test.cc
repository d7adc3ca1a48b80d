#include "voxmocap/core/rig.h"

#include <gtest/gtest.h>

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

TEST(Rig, LoadOfMissingFileIsAnIoError) {
  EXPECT_THROW(Rig::Load("/nonexistent/rig.json"), std::runtime_error);
}

}  // namespace
}  // namespace voxmocap
