// Finding the calibration ball in one depth image: the pixels nearer than the empty scene,
// split into connected pieces, and per piece a sample-consensus sphere of the known radius
// (PCL's sphere model under RANSAC) refined by least squares with robust weights. The
// centre is in the sensor's camera frame (OpenCV axes, metres): calibration knows no pose yet.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "voxmocap/core/depth_frame.h"
#include "voxmocap/core/intrinsics.h"

namespace voxmocap {

struct BallDetectorConfig {
  // The ball's radius, known in advance (a gym ball, a painted sphere).
  double radius_m = 0.20;
  // Foreground: nearer than the background by more than margin_m + margin_per_m2 * z^2.
  double margin_m = 0.03;
  double margin_per_m2 = 0.005;
  // Pieces of fewer pixels are not the ball (at 3.5 m a 10 cm ball still covers ~800 px).
  int min_pixels = 150;
  // RANSAC: inlier distance to the sphere surface, threshold_m + threshold_per_m2 * z^2
  // (the depth noise grows as z^2), at most this many candidate points and iterations.
  double threshold_m = 0.008;
  double threshold_per_m2 = 0.003;
  int max_sample_points = 3000;
  int ransac_iterations = 300;
  // The sample-consensus models may have radii within this fraction of radius_m.
  double radius_tolerance = 0.15;
  // A fit is the ball only with at least this share of its piece's points as inliers
  // and this many inliers.
  double min_inlier_fraction = 0.4;
  int min_inliers = 100;
  // Least-squares refinement: Gauss-Newton steps with Tukey weights of this many robust sigmas.
  int refine_iterations = 10;
  double tukey_sigmas = 3.0;

  // Throws std::invalid_argument naming the field.
  void Validate() const;
};

struct BallDetection {
  bool found = false;
  Eigen::Vector3d centre_m = Eigen::Vector3d::Zero();  // camera frame
  int num_points = 0;     // foreground points of the chosen piece
  int num_inliers = 0;    // points within the threshold of the refined sphere
  double rms_m = 0;       // rms distance of the inliers to the refined sphere
  // The radius of a free least-squares sphere through the inliers: far from radius_m
  // means the wrong ball (or the wrong radius given).
  double fitted_radius_m = 0;
};

// The ball in `depth` against `background` (both uint16 mm, 0 = no reading; the background
// a median of empty-scene frames). Throws std::invalid_argument for a bad config or sizes.
BallDetection DetectBall(const Intrinsics& k, const DepthView& depth, const DepthView& background,
                         const BallDetectorConfig& config);

// The least-squares sphere of fixed `radius_m` through `points` (camera frame), started at
// `centre`: Gauss-Newton on sum w (|p - c| - r)^2 with Tukey weights (scale: the median
// absolute residual). `inlier_threshold_m` bounds the points that take part at all.
// Returns the centre; `rms_m` and `num_inliers` describe the final fit.
Eigen::Vector3d RefineSphere(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& centre,
                             double radius_m, double inlier_threshold_m, int iterations, double tukey_sigmas,
                             double* rms_m, int* num_inliers);

// The free-radius least-squares sphere (algebraic fit, then Gauss-Newton): centre and radius.
void FitFreeSphere(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* centre, double* radius_m);

}  // namespace voxmocap
