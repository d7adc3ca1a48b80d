#include "voxmocap/calibrate/ball_detector.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Dense>
#include <pcl/console/print.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_sphere.h>

#include "voxmocap/core/check.h"
#include "voxmocap/core/rig.h"
#include "voxmocap/segment/foreground.h"

namespace voxmocap {

void BallDetectorConfig::Validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0; };
  VOXMOCAP_CHECK(pos(radius_m) && radius_m < 2, "ball.radius_m: must be in (0, 2) m, got " << radius_m);
  VOXMOCAP_CHECK(nonneg(margin_m), "ball.margin_m: must be >= 0, got " << margin_m);
  VOXMOCAP_CHECK(nonneg(margin_per_m2), "ball.margin_per_m2: must be >= 0, got " << margin_per_m2);
  VOXMOCAP_CHECK(min_pixels >= 4, "ball.min_pixels: must be >= 4, got " << min_pixels);
  VOXMOCAP_CHECK(pos(threshold_m), "ball.threshold_m: must be > 0, got " << threshold_m);
  VOXMOCAP_CHECK(nonneg(threshold_per_m2), "ball.threshold_per_m2: must be >= 0, got " << threshold_per_m2);
  VOXMOCAP_CHECK(max_sample_points >= 4, "ball.max_sample_points: must be >= 4, got " << max_sample_points);
  VOXMOCAP_CHECK(ransac_iterations >= 1, "ball.ransac_iterations: must be >= 1, got " << ransac_iterations);
  VOXMOCAP_CHECK(pos(radius_tolerance) && radius_tolerance < 1,
                 "ball.radius_tolerance: must be in (0, 1), got " << radius_tolerance);
  VOXMOCAP_CHECK(nonneg(min_inlier_fraction) && min_inlier_fraction <= 1,
                 "ball.min_inlier_fraction: must be in [0, 1], got " << min_inlier_fraction);
  VOXMOCAP_CHECK(min_inliers >= 4, "ball.min_inliers: must be >= 4, got " << min_inliers);
  VOXMOCAP_CHECK(refine_iterations >= 0, "ball.refine_iterations: must be >= 0, got " << refine_iterations);
  VOXMOCAP_CHECK(pos(tukey_sigmas), "ball.tukey_sigmas: must be > 0, got " << tukey_sigmas);
}

namespace {

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

}  // namespace

Eigen::Vector3d RefineSphere(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& start,
                             double radius_m, double inlier_threshold_m, int iterations, double tukey_sigmas,
                             double* rms_m, int* num_inliers) {
  Eigen::Vector3d c = start;
  std::vector<double> abs_res;
  for (int it = 0; it < iterations; ++it) {
    // Robust scale from the points within the threshold: 1.4826 * MAD of their residuals.
    abs_res.clear();
    for (const auto& p : points) {
      const double r = std::abs((p - c).norm() - radius_m);
      if (r < inlier_threshold_m) abs_res.push_back(r);
    }
    if (abs_res.size() < 4) break;
    const double sigma = std::max(1.4826 * Median(abs_res), 1e-4);
    const double cutoff = std::min(tukey_sigmas * sigma, inlier_threshold_m);
    Eigen::Matrix3d jtj = Eigen::Matrix3d::Zero();
    Eigen::Vector3d jtr = Eigen::Vector3d::Zero();
    for (const auto& p : points) {
      const Eigen::Vector3d d = p - c;
      const double n = d.norm();
      if (n < 1e-9) continue;
      const double r = n - radius_m;
      if (std::abs(r) >= cutoff) continue;
      const double u = r / cutoff;
      const double w = (1 - u * u) * (1 - u * u);
      // d r / d c = -d / n
      const Eigen::Vector3d j = -d / n;
      jtj += w * j * j.transpose();
      jtr += w * j * r;
    }
    const Eigen::Vector3d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    c += step;
    if (step.norm() < 1e-7) break;
  }
  double sum2 = 0;
  int n = 0;
  for (const auto& p : points) {
    const double r = (p - c).norm() - radius_m;
    if (std::abs(r) < inlier_threshold_m) {
      sum2 += r * r;
      ++n;
    }
  }
  if (rms_m) *rms_m = n > 0 ? std::sqrt(sum2 / n) : 0;
  if (num_inliers) *num_inliers = n;
  return c;
}

void FitFreeSphere(const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* centre, double* radius_m) {
  VOXMOCAP_CHECK(points.size() >= 4, "FitFreeSphere: need at least 4 points, got " << points.size());
  // Algebraic fit: |p|^2 = 2 c.p + (r^2 - |c|^2), linear in (c, k).
  Eigen::MatrixXd a(points.size(), 4);
  Eigen::VectorXd b(points.size());
  const Eigen::Vector3d mean = [&] {
    Eigen::Vector3d m = Eigen::Vector3d::Zero();
    for (const auto& p : points) m += p;
    return Eigen::Vector3d(m / points.size());
  }();
  for (size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d q = points[i] - mean;
    a.row(i) << 2 * q.x(), 2 * q.y(), 2 * q.z(), 1.0;
    b(i) = q.squaredNorm();
  }
  const Eigen::Vector4d x = a.colPivHouseholderQr().solve(b);
  Eigen::Vector3d c = x.head<3>();
  double r = std::sqrt(std::max(x(3) + c.squaredNorm(), 0.0));
  // Geometric refinement of (c, r).
  for (int it = 0; it < 10; ++it) {
    Eigen::Matrix4d jtj = Eigen::Matrix4d::Zero();
    Eigen::Vector4d jtr = Eigen::Vector4d::Zero();
    for (const auto& p : points) {
      const Eigen::Vector3d d = p - mean - c;
      const double n = d.norm();
      if (n < 1e-9) continue;
      Eigen::Vector4d j;
      j << -d / n, -1.0;
      const double res = n - r;
      jtj += j * j.transpose();
      jtr += j * res;
    }
    const Eigen::Vector4d step = jtj.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    c += step.head<3>();
    r += step(3);
    if (step.norm() < 1e-8) break;
  }
  *centre = c + mean;
  *radius_m = r;
}

BallDetection DetectBall(const Intrinsics& k, const DepthView& depth, const DepthView& background,
                         const BallDetectorConfig& config) {
  config.Validate();
  // A frame without the ball is normal here: PCL would print "found no model" for each.
  static const bool quiet = [] {
    pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
    return true;
  }();
  (void)quiet;
  k.Validate("ball intrinsics");
  // The camera's own frame: no pose is known yet, and the working volume is everywhere.
  Sensor camera;
  camera.name = "calibration";
  camera.intrinsics = k;
  CheckImageSize(camera, depth.width, depth.height, "ball depth");
  CheckImageSize(camera, background.width, background.height, "ball background");
  SegmentConfig seg;
  seg.margin_m = config.margin_m;
  seg.margin_per_m2 = config.margin_per_m2;
  seg.volume_min_m = Eigen::Vector3d::Constant(-1e3);
  seg.volume_max_m = Eigen::Vector3d::Constant(1e3);
  seg.min_component_px = config.min_pixels;
  std::vector<int32_t> labels;
  const std::vector<Component> pieces =
      ForegroundComponents(camera, depth, ForegroundMask(camera, depth, background, seg), seg, &labels);

  BallDetection best;
  for (const Component& piece : pieces) {
    std::vector<Eigen::Vector3d> points;
    points.reserve(piece.num_pixels);
    std::vector<double> zs;
    for (int row = 0; row < depth.height; ++row) {
      for (int col = 0; col < depth.width; ++col) {
        const size_t i = static_cast<size_t>(row) * depth.width + col;
        if (labels[i] != piece.id) continue;
        const double z = depth.data[i] * 1e-3;
        const Eigen::Vector2d xy = k.Unproject(col, row);
        points.emplace_back(xy.x() * z, xy.y() * z, z);
        zs.push_back(z);
      }
    }
    if (static_cast<int>(points.size()) < config.min_pixels) continue;
    const double z = Median(zs);
    const double threshold = config.threshold_m + config.threshold_per_m2 * z * z;

    // Sample consensus on an even subsample (every k-th point: deterministic).
    pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
    const size_t stride = std::max<size_t>(1, (points.size() + config.max_sample_points - 1) / config.max_sample_points);
    for (size_t i = 0; i < points.size(); i += stride) {
      cloud->push_back(pcl::PointXYZ(static_cast<float>(points[i].x()), static_cast<float>(points[i].y()),
                                     static_cast<float>(points[i].z())));
    }
    if (cloud->size() < 4) continue;
    // random = false: PCL seeds its generator with a fixed value, so the fit is repeatable.
    pcl::SampleConsensusModelSphere<pcl::PointXYZ>::Ptr model(
        new pcl::SampleConsensusModelSphere<pcl::PointXYZ>(cloud, false));
    model->setRadiusLimits(config.radius_m * (1 - config.radius_tolerance),
                           config.radius_m * (1 + config.radius_tolerance));
    pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, threshold);
    ransac.setMaxIterations(config.ransac_iterations);
    ransac.setProbability(0.999);
    if (!ransac.computeModel()) continue;
    Eigen::VectorXf coefficients;
    ransac.getModelCoefficients(coefficients);
    if (coefficients.size() < 4 || !coefficients.allFinite()) continue;
    Eigen::Vector3d centre = coefficients.head<3>().cast<double>();
    double rms = 0;
    int inliers = 0;
    centre = RefineSphere(points, centre, config.radius_m, threshold, config.refine_iterations, config.tukey_sigmas,
                          &rms, &inliers);
    if (!centre.allFinite() || centre.z() <= 0) continue;
    if (inliers < config.min_inliers || inliers < config.min_inlier_fraction * points.size()) continue;
    if (best.found && inliers <= best.num_inliers) continue;
    best.found = true;
    best.centre_m = centre;
    best.num_points = static_cast<int>(points.size());
    best.num_inliers = inliers;
    best.rms_m = rms;
    std::vector<Eigen::Vector3d> inlier_points;
    inlier_points.reserve(inliers);
    for (const auto& p : points) {
      if (std::abs((p - centre).norm() - config.radius_m) < threshold) inlier_points.push_back(p);
    }
    Eigen::Vector3d free_centre;
    double free_radius = 0;
    FitFreeSphere(inlier_points, &free_centre, &free_radius);
    best.fitted_radius_m = free_radius;
  }
  return best;
}

}  // namespace voxmocap
