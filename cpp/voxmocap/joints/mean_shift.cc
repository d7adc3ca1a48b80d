#include "voxmocap/joints/mean_shift.h"

#include <cmath>

#include "voxmocap/core/check.h"

namespace voxmocap {

void MeanShiftConfig::Validate() const {
  VOXMOCAP_CHECK(std::isfinite(start_radius_m) && start_radius_m > 0, "mean_shift.start_radius_m: must be > 0");
  VOXMOCAP_CHECK(std::isfinite(target_radius_m) && target_radius_m > 0 && target_radius_m <= start_radius_m,
                 "mean_shift.target_radius_m: must be in (0, start_radius_m]");
  VOXMOCAP_CHECK(shrink > 0 && shrink < 1, "mean_shift.shrink: must be in (0, 1), got " << shrink);
  VOXMOCAP_CHECK(min_density_ratio >= 0 && min_density_ratio <= 1, "mean_shift.min_density_ratio: must be in [0, 1]");
  VOXMOCAP_CHECK(max_iterations >= 1, "mean_shift.max_iterations: must be >= 1");
  VOXMOCAP_CHECK(tolerance_m > 0, "mean_shift.tolerance_m: must be > 0");
  VOXMOCAP_CHECK(min_weight >= 0, "mean_shift.min_weight: must be >= 0");
  VOXMOCAP_CHECK(min_support >= 0, "mean_shift.min_support: must be >= 0");
}

namespace {

// The candidate cells of one joint, copied together so the iterations stream through memory.
struct Cloud {
  std::vector<Eigen::Vector3d> p;
  std::vector<double> w;
};

Cloud Gather(const float* points, const float* weights, int64_t n, float min_weight) {
  Cloud c;
  for (int64_t i = 0; i < n; ++i) {
    if (!(weights[i] >= min_weight) || weights[i] <= 0) continue;
    c.p.emplace_back(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
    c.w.push_back(weights[i]);
  }
  return c;
}

// One weighted mean-shift step with the Epanechnikov kernel (1 - d^2 / r^2) in the window:
// the new centre and the plain weight inside the window.
struct Step {
  Eigen::Vector3d centre;
  double kernel_weight, window_weight;
};

Step Shift(const Cloud& c, const Eigen::Vector3d& x, double r) {
  const double r2 = r * r;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double ksum = 0, wsum = 0;
  for (size_t i = 0; i < c.p.size(); ++i) {
    const double d2 = (c.p[i] - x).squaredNorm();
    if (d2 >= r2) continue;
    const double k = c.w[i] * (1.0 - d2 / r2);
    sum += k * c.p[i];
    ksum += k;
    wsum += c.w[i];
  }
  return {ksum > 0 ? Eigen::Vector3d(sum / ksum) : x, ksum, wsum};
}

JointEstimate Run(const Cloud& c, const MeanShiftConfig& cfg) {
  JointEstimate out;
  double total = 0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < c.p.size(); ++i) {
    total += c.w[i];
    x += c.w[i] * c.p[i];
  }
  if (total <= 0) return out;
  x /= total;  // the weighted barycentre, as in the paper's Figure 5
  auto converge = [&](Eigen::Vector3d start, double r, double* window_weight) {
    Step s{start, 0, 0};
    for (int it = 0; it < cfg.max_iterations; ++it) {
      s = Shift(c, start, r);
      const bool done = (s.centre - start).norm() < cfg.tolerance_m;
      start = s.centre;
      if (done) break;
    }
    *window_weight = Shift(c, start, r).window_weight;
    return start;
  };
  double r = cfg.start_radius_m, weight = 0;
  x = converge(x, r, &weight);
  double density = weight / (r * r * r);
  while (r > cfg.target_radius_m) {
    const double r_next = std::max(cfg.target_radius_m, r * cfg.shrink);
    double w_next = 0;
    const Eigen::Vector3d x_next = converge(x, r_next, &w_next);
    const double d_next = w_next / (r_next * r_next * r_next);
    // Compactness dropped: the smaller window fell into a hole; keep the larger one.
    if (d_next < cfg.min_density_ratio * density) break;
    x = x_next;
    r = r_next;
    weight = w_next;
    density = d_next;
  }
  out.position_m = x;
  out.support = weight;
  out.confidence = weight / total;
  out.radius_m = r;
  out.found = weight >= cfg.min_support;
  if (!out.found) out.position_m.setConstant(std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace

JointEstimate MeanShiftMode(const float* points, const float* weights, int64_t n, const MeanShiftConfig& cfg) {
  cfg.Validate();
  VOXMOCAP_CHECK(n >= 0, "mean_shift: negative point count");
  return Run(Gather(points, weights, n, cfg.min_weight), cfg);
}

std::array<JointEstimate, kNumJoints> EstimateJoints(const float* points, const float* posteriors, int64_t n,
                                                     int num_parts, const MeanShiftConfig& cfg) {
  cfg.Validate();
  VOXMOCAP_CHECK(num_parts == kNumParts, "estimate_joints: posteriors have " << num_parts << " parts, the table has "
                                                                           << kNumParts);
  std::array<JointEstimate, kNumJoints> out;
#pragma omp parallel for schedule(dynamic, 1)
  for (int j = 0; j < kNumJoints; ++j) {
    std::vector<float> w(n, 0.0f);
    for (int part = 0; part < kNumParts; ++part) {
      if (kBodyParts[part].feeds_joint != j) continue;
      for (int64_t i = 0; i < n; ++i) w[i] += posteriors[i * num_parts + part];
    }
    out[j] = Run(Gather(points, w.data(), n, cfg.min_weight), cfg);
  }
  return out;
}

JointEstimate MeanShiftModeReference(const float* points, const float* weights, int64_t n,
                                     const MeanShiftConfig& cfg) {
  cfg.Validate();
  // Straight from the definition, over every cell: weighted barycentre, then mean shift
  // at shrinking radii with the step-back rule.
  auto usable = [&](int64_t i) { return weights[i] >= cfg.min_weight && weights[i] > 0; };
  auto point = [&](int64_t i) { return Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]); };
  JointEstimate out;
  double total = 0;
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int64_t i = 0; i < n; ++i)
    if (usable(i)) {
      total += weights[i];
      x += double(weights[i]) * point(i);
    }
  if (total <= 0) return out;
  x /= total;
  auto in_window = [&](const Eigen::Vector3d& c, double r) {
    double w = 0;
    for (int64_t i = 0; i < n; ++i)
      if (usable(i) && (point(i) - c).squaredNorm() < r * r) w += weights[i];
    return w;
  };
  auto converge = [&](Eigen::Vector3d c, double r) {
    for (int it = 0; it < cfg.max_iterations; ++it) {
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      double ksum = 0;
      for (int64_t i = 0; i < n; ++i) {
        if (!usable(i)) continue;
        const double d2 = (point(i) - c).squaredNorm();
        if (d2 >= r * r) continue;
        const double k = weights[i] * (1.0 - d2 / (r * r));
        sum += k * point(i);
        ksum += k;
      }
      const Eigen::Vector3d next = ksum > 0 ? Eigen::Vector3d(sum / ksum) : c;
      const bool done = (next - c).norm() < cfg.tolerance_m;
      c = next;
      if (done) break;
    }
    return c;
  };
  double r = cfg.start_radius_m;
  x = converge(x, r);
  double weight = in_window(x, r);
  double density = weight / (r * r * r);
  while (r > cfg.target_radius_m) {
    const double r_next = std::max(cfg.target_radius_m, r * cfg.shrink);
    const Eigen::Vector3d x_next = converge(x, r_next);
    const double w_next = in_window(x_next, r_next);
    const double d_next = w_next / (r_next * r_next * r_next);
    if (d_next < cfg.min_density_ratio * density) break;
    x = x_next;
    r = r_next;
    weight = w_next;
    density = d_next;
  }
  out.support = weight;
  out.confidence = weight / total;
  out.radius_m = r;
  out.found = weight >= cfg.min_support;
  out.position_m = out.found ? x : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  return out;
}

}  // namespace voxmocap
