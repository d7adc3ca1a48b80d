// Pinhole camera intrinsics with Brown-Conrady distortion (k1, k2, p1, p2, k3),
// the model OpenCV and OpenNI2 calibration tools produce.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

namespace voxmocap {

struct Intrinsics {
  int width = 640;
  int height = 480;
  double fx = 570.3;
  double fy = 570.3;
  double cx = 319.5;
  double cy = 239.5;
  // k1, k2, p1, p2, k3 in OpenCV's order.
  std::array<double, 5> distortion{0, 0, 0, 0, 0};

  // The Asus Xtion PRO LIVE / Kinect v1 depth camera at 640x480 (docs/architecture.md, conventions).
  static Intrinsics XtionDefault();

  bool HasDistortion() const;

  // Camera frame (OpenCV: x right, y down, z forward) -> image coordinates in pixels,
  // distortion applied. The point must have z > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_camera) const;

  // Normalised undistorted image coordinates (x/z, y/z) of pixel (u, v): the inverse of
  // Project's distortion, by fixed-point iteration (the way OpenCV's undistortPoints does).
  Eigen::Vector2d Unproject(double u_px, double v_px) const;

  // Throws std::invalid_argument naming the field (with `where` as prefix) when a value
  // is out of range: size <= 0, focal length <= 0 or not finite, non-finite terms.
  void Validate(const std::string& where = "intrinsics") const;

  std::string ToJson() const;
  static Intrinsics FromJson(const std::string& text);

  bool operator==(const Intrinsics& other) const;
};

// Pixel index of image coordinates (u, v): the pixel whose centre is nearest.
// Pixel (0, 0) has its centre at (0, 0), so the image spans [-0.5, width - 0.5).
inline bool PixelOf(const Intrinsics& k, double u_px, double v_px, int* col, int* row) {
  // Compare before converting to int: casting a huge or NaN double is undefined.
  if (!(u_px >= -0.5 && u_px < k.width - 0.5 && v_px >= -0.5 && v_px < k.height - 0.5)) {
    return false;
  }
  *col = static_cast<int>(u_px + 0.5);
  *row = static_cast<int>(v_px + 0.5);
  return true;
}

}  // namespace voxmocap
