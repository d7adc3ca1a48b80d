#include "voxmocap/core/intrinsics.h"

#include <gtest/gtest.h>

#include <string>

namespace voxmocap {
namespace {

Intrinsics Distorted() {
  Intrinsics k;
  k.distortion = {0.05, -0.12, 0.001, -0.0015, 0.02};
  return k;
}

TEST(Intrinsics, XtionDefaultsMatchTheDesign) {
  const Intrinsics k = Intrinsics::XtionDefault();
  EXPECT_EQ(k.width, 640);
  EXPECT_EQ(k.height, 480);
  EXPECT_DOUBLE_EQ(k.fx, 570.3);
  EXPECT_FALSE(k.HasDistortion());
  // About 58 degrees of horizontal field of view.
  EXPECT_NEAR(2 * std::atan(320 / k.fx) * 180 / M_PI, 58.6, 0.5);
}

TEST(Intrinsics, UnprojectInvertsProjectWithDistortion) {
  const Intrinsics k = Distorted();
  for (double x : {-0.5, -0.1, 0.0, 0.3, 0.5}) {
    for (double y : {-0.4, 0.0, 0.2, 0.38}) {
      const Eigen::Vector2d uv = k.Project({x * 2.0, y * 2.0, 2.0});
      const Eigen::Vector2d back = k.Unproject(uv.x(), uv.y());
      EXPECT_NEAR(back.x(), x, 1e-9);
      EXPECT_NEAR(back.y(), y, 1e-9);
    }
  }
}

TEST(Intrinsics, PrincipalPointProjectsToItself) {
  const Intrinsics k = Distorted();
  const Eigen::Vector2d uv = k.Project({0, 0, 1.7});
  EXPECT_DOUBLE_EQ(uv.x(), k.cx);
  EXPECT_DOUBLE_EQ(uv.y(), k.cy);
}

TEST(Intrinsics, JsonRoundTrip) {
  const Intrinsics k = Distorted();
  EXPECT_EQ(Intrinsics::FromJson(k.ToJson()), k);
}

std::string ErrorOf(const std::string& text) {
  try {
    Intrinsics::FromJson(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Intrinsics, LoaderNamesTheBadField) {
  EXPECT_NE(ErrorOf(R"({"width":640,"height":480,"fy":570,"cx":320,"cy":240})").find("missing key 'fx'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"width":640,"height":480,"fx":0,"fy":570,"cx":320,"cy":240})").find("intrinsics.fx"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"width":-1,"height":480,"fx":5,"fy":570,"cx":320,"cy":240})").find("intrinsics.width"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"width":640,"height":480,"fx":5,"fy":5,"cx":320,"cy":240,"distortion":[1,2]})")
                .find("intrinsics.distortion"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"width":640,"height":480,"fx":"a","fy":5,"cx":320,"cy":240})").find("intrinsics.fx"),
            std::string::npos);
  EXPECT_NE(ErrorOf(R"({"width":640,"height":480,"fx":NaN})").find("not valid JSON"), std::string::npos);
  EXPECT_NE(ErrorOf("[1, 2]").find("expected a JSON object"), std::string::npos);
}

TEST(Intrinsics, PixelOfRejectsOutsideAndNan) {
  const Intrinsics k;
  int c = -1, r = -1;
  EXPECT_TRUE(PixelOf(k, -0.49, -0.49, &c, &r));
  EXPECT_EQ(c, 0);
  EXPECT_EQ(r, 0);
  EXPECT_TRUE(PixelOf(k, 639.49, 479.49, &c, &r));
  EXPECT_EQ(c, 639);
  EXPECT_EQ(r, 479);
  EXPECT_FALSE(PixelOf(k, 639.5, 10, &c, &r));
  EXPECT_FALSE(PixelOf(k, -0.51, 10, &c, &r));
  EXPECT_FALSE(PixelOf(k, std::nan(""), 10, &c, &r));
  EXPECT_FALSE(PixelOf(k, 1e300, 10, &c, &r));
}

}  // namespace
}  // namespace voxmocap
