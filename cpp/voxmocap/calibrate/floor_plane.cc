#include "voxmocap/calibrate/floor_plane.h"

#include <cmath>

#include <Eigen/Dense>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/sample_consensus/ransac.h>
#include <pcl/sample_consensus/sac_model_perpendicular_plane.h>

#include "voxmocap/core/check.h"

namespace voxmocap {

void FloorConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(max_tilt_deg) && max_tilt_deg > 0 && max_tilt_deg < 90,
                 "floor.max_tilt_deg: must be in (0, 90), got " << max_tilt_deg);
  VOXMOCAP_CHECK(std::isfinite(threshold_m) && threshold_m > 0, "floor.threshold_m: must be > 0, got " << threshold_m);
  VOXMOCAP_CHECK(std::isfinite(threshold_per_m2) && threshold_per_m2 >= 0,
                 "floor.threshold_per_m2: must be >= 0, got " << threshold_per_m2);
  VOXMOCAP_CHECK(ransac_iterations >= 1, "floor.ransac_iterations: must be >= 1, got " << ransac_iterations);
  VOXMOCAP_CHECK(pixel_stride >= 1, "floor.pixel_stride: must be >= 1, got " << pixel_stride);
  VOXMOCAP_CHECK(min_inliers >= 3, "floor.min_inliers: must be >= 3, got " << min_inliers);
}

void BackProjectSubsampled(const Intrinsics& k, const DepthView& depth, const Eigen::Matrix4d& frame_from_camera,
                           int stride, std::vector<Eigen::Vector3d>* points, std::vector<double>* depths_m) {
  VOXMOCAP_CHECK(depth.width == k.width && depth.height == k.height,
                 "floor depth: image is " << depth.width << "x" << depth.height << ", sensor is " << k.width << "x"
                                          << k.height);
  VOXMOCAP_CHECK(stride >= 1, "floor: stride must be >= 1");
  const Eigen::Matrix3d r = frame_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d t = frame_from_camera.block<3, 1>(0, 3);
  for (int row = stride / 2; row < depth.height; row += stride) {
    for (int col = stride / 2; col < depth.width; col += stride) {
      const uint16_t d = depth.at(col, row);
      if (d == 0) continue;
      const double z = d * 1e-3;
      const Eigen::Vector2d xy = k.Unproject(col, row);
      points->push_back(r * Eigen::Vector3d(xy.x() * z, xy.y() * z, z) + t);
      depths_m->push_back(z);
    }
  }
}

FloorPlane FitFloorPlane(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& depths_m,
                         const Eigen::Vector3d& up_hint, const FloorConfig& c) {
  c.Validate();
  VOXMOCAP_CHECK(points.size() == depths_m.size(), "floor: one depth a point");
  VOXMOCAP_CHECK(up_hint.allFinite() && up_hint.norm() > 0, "floor: the up hint must be a finite non-zero vector");
  VOXMOCAP_CHECK(static_cast<int>(points.size()) >= c.min_inliers,
                 "floor: only " << points.size() << " points of the empty scene (need " << c.min_inliers << ")");
  const Eigen::Vector3d up = up_hint.normalized();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  cloud->reserve(points.size());
  double mean_z = 0;
  for (size_t i = 0; i < points.size(); ++i) {
    cloud->push_back(pcl::PointXYZ(static_cast<float>(points[i].x()), static_cast<float>(points[i].y()),
                                   static_cast<float>(points[i].z())));
    mean_z += depths_m[i];
  }
  mean_z /= points.size();
  // Sample consensus with one threshold (at the mean depth); the refinement below uses
  // each point's own.
  pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>::Ptr model(
      new pcl::SampleConsensusModelPerpendicularPlane<pcl::PointXYZ>(cloud, false));
  model->setAxis(up.cast<float>());
  model->setEpsAngle(c.max_tilt_deg * M_PI / 180.0);
  pcl::RandomSampleConsensus<pcl::PointXYZ> ransac(model, c.threshold_m + c.threshold_per_m2 * mean_z * mean_z);
  ransac.setMaxIterations(c.ransac_iterations);
  VOXMOCAP_CHECK(ransac.computeModel(), "floor: no plane facing up found in the empty scene");
  Eigen::VectorXf coeff;
  ransac.getModelCoefficients(coeff);
  VOXMOCAP_CHECK(coeff.size() == 4 && coeff.allFinite(), "floor: sample consensus gave no plane");
  Eigen::Vector3d n = coeff.head<3>().cast<double>();
  double d = coeff(3) / n.norm();
  n.normalize();
  if (n.dot(up) < 0) {
    n = -n;
    d = -d;
  }
  // Weighted total least squares over the inliers (weights 1 / sigma^2, sigma growing as
  // z^2), a few rounds as the inlier set settles.
  FloorPlane out;
  for (int round = 0; round < 6; ++round) {
    double total = 0;
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::vector<size_t> inliers;
    std::vector<double> weights;
    for (size_t i = 0; i < points.size(); ++i) {
      const double z = depths_m[i];
      const double tol = c.threshold_m + c.threshold_per_m2 * z * z;
      if (std::abs(n.dot(points[i]) + d) > tol) continue;
      const double w = 1.0 / (tol * tol);
      inliers.push_back(i);
      weights.push_back(w);
      total += w;
      mean += w * points[i];
    }
    VOXMOCAP_CHECK(static_cast<int>(inliers.size()) >= c.min_inliers,
                   "floor: the plane found has only " << inliers.size() << " points (need " << c.min_inliers << ")");
    mean /= total;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (size_t j = 0; j < inliers.size(); ++j) {
      const Eigen::Vector3d q = points[inliers[j]] - mean;
      cov += weights[j] * q * q.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    Eigen::Vector3d n2 = es.eigenvectors().col(0);
    if (n2.dot(up) < 0) n2 = -n2;
    n = n2;
    d = -n.dot(mean);
    double sum2 = 0;
    for (size_t j = 0; j < inliers.size(); ++j) {
      const double e = n.dot(points[inliers[j]]) + d;
      sum2 += e * e;
    }
    out.num_inliers = static_cast<int>(inliers.size());
    out.rms_m = std::sqrt(sum2 / inliers.size());
  }
  out.normal = n;
  out.offset_m = d;
  return out;
}

Eigen::Matrix4d WorldFromFloor(const FloorPlane& floor, const Eigen::Vector3d& forward, const Eigen::Vector3d& centre) {
  const Eigen::Vector3d z = floor.normal.normalized();
  Eigen::Vector3d x = forward - forward.dot(z) * z;
  VOXMOCAP_CHECK(x.norm() > 1e-6, "floor: the reference sensor looks straight at the floor (no forward direction)");
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  // The point of the floor under `centre`.
  const Eigen::Vector3d origin = centre - (z.dot(centre) + floor.offset_m) * z;
  Eigen::Matrix3d r;
  r.row(0) = x;
  r.row(1) = y;
  r.row(2) = z;
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = r;
  m.block<3, 1>(0, 3) = -r * origin;
  return m;
}

}  // namespace voxmocap
