#include "voxmocap/calibrate/track_registration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "voxmocap/core/check.h"

namespace voxmocap {

void TrackRegistrationConfig::Validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0; };
  VOXMOCAP_CHECK(pos(frame_period_us), "registration.frame_period_us: must be > 0, got " << frame_period_us);
  VOXMOCAP_CHECK(std::isfinite(max_time_offset_us) && max_time_offset_us >= 0,
                 "registration.max_time_offset_us: must be >= 0, got " << max_time_offset_us);
  VOXMOCAP_CHECK(pos(sigma_m), "registration.sigma_m: must be > 0, got " << sigma_m);
  VOXMOCAP_CHECK(std::isfinite(sigma_per_m2) && sigma_per_m2 >= 0,
                 "registration.sigma_per_m2: must be >= 0, got " << sigma_per_m2);
  VOXMOCAP_CHECK(pos(outlier_sigmas), "registration.outlier_sigmas: must be > 0, got " << outlier_sigmas);
  VOXMOCAP_CHECK(std::isfinite(min_outlier_m) && min_outlier_m >= 0,
                 "registration.min_outlier_m: must be >= 0, got " << min_outlier_m);
  VOXMOCAP_CHECK(outlier_rounds >= 0, "registration.outlier_rounds: must be >= 0, got " << outlier_rounds);
  VOXMOCAP_CHECK(iterations >= 1, "registration.iterations: must be >= 1, got " << iterations);
  VOXMOCAP_CHECK(pos(acceleration_sigma_mps2),
                 "registration.acceleration_sigma_mps2: must be > 0, got " << acceleration_sigma_mps2);
  VOXMOCAP_CHECK(min_common >= 3, "registration.min_common: must be >= 3, got " << min_common);
}

Eigen::Matrix4d RigidAlign(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                           const std::vector<double>& weights) {
  VOXMOCAP_CHECK(a.size() == b.size(), "RigidAlign: " << a.size() << " points against " << b.size());
  VOXMOCAP_CHECK(weights.empty() || weights.size() == a.size(), "RigidAlign: one weight a point");
  VOXMOCAP_CHECK(a.size() >= 3, "RigidAlign: need at least 3 point pairs, got " << a.size());
  double total = 0;
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    total += w;
    ma += w * a[i];
    mb += w * b[i];
  }
  VOXMOCAP_CHECK(total > 0, "RigidAlign: the weights sum to zero");
  ma /= total;
  mb /= total;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i < a.size(); ++i) {
    const double w = weights.empty() ? 1.0 : weights[i];
    cov += w * (b[i] - mb) * (a[i] - ma).transpose();
  }
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  const Eigen::Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = r;
  m.block<3, 1>(0, 3) = mb - r * ma;
  return m;
}

namespace {

// Catmull-Rom weights of knots k-1..k+2 at u in [0, 1) and their derivatives in u.
void Basis(double u, double w[4], double dw[4]) {
  const double u2 = u * u, u3 = u2 * u;
  w[0] = 0.5 * (-u3 + 2 * u2 - u);
  w[1] = 0.5 * (3 * u3 - 5 * u2 + 2);
  w[2] = 0.5 * (-3 * u3 + 4 * u2 + u);
  w[3] = 0.5 * (u3 - u2);
  dw[0] = 0.5 * (-3 * u2 + 4 * u - 1);
  dw[1] = 0.5 * (9 * u2 - 10 * u);
  dw[2] = 0.5 * (-9 * u2 + 8 * u + 1);
  dw[3] = 0.5 * (3 * u2 - 2 * u);
}

// The segment and knot indices (clamped) of time t on the knots.
void Locate(int num_knots, double t0, double period, double t, int idx[4], double* u) {
  double s = (t - t0) / period;
  s = std::clamp(s, 0.0, static_cast<double>(num_knots - 1));
  int k = static_cast<int>(std::floor(s));
  if (k >= num_knots - 1) k = num_knots - 2;
  if (k < 0) k = 0;
  *u = s - k;
  for (int j = 0; j < 4; ++j) idx[j] = std::clamp(k - 1 + j, 0, num_knots - 1);
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  const size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + mid, v.end());
  return v[mid];
}

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return m;
}

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle < 1e-12) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The reference track by linear interpolation at time t, where two of its samples bracket
// t within max_gap; false elsewhere.
bool InterpolateLinear(const std::vector<double>& times, const std::vector<Eigen::Vector3d>& centres, double t,
                       double max_gap, Eigen::Vector3d* out) {
  auto it = std::upper_bound(times.begin(), times.end(), t);
  if (it == times.begin() || it == times.end()) {
    if (!times.empty() && std::abs(times.back() - t) < 1e-6) {
      *out = centres.back();
      return true;
    }
    return false;
  }
  const size_t j = static_cast<size_t>(it - times.begin());
  const double ta = times[j - 1], tb = times[j];
  if (tb - ta > max_gap) return false;
  const double u = (t - ta) / (tb - ta);
  *out = (1 - u) * centres[j - 1] + u * centres[j];
  return true;
}

// Rigid alignment that drops pairs far from the consensus in a few rounds. Returns the
// median residual of the kept pairs; `keep` marks them.
double RobustAlign(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                   double min_outlier_m, Eigen::Matrix4d* b_from_a, std::vector<uint8_t>* keep) {
  keep->assign(a.size(), 1);
  std::vector<double> w(a.size(), 1.0);
  double median = std::numeric_limits<double>::infinity();
  for (int round = 0; round < 5; ++round) {
    int n = 0;
    for (double x : w) n += x > 0;
    if (n < 3) break;
    *b_from_a = RigidAlign(a, b, w);
    const Eigen::Matrix3d r = b_from_a->block<3, 3>(0, 0);
    const Eigen::Vector3d t = b_from_a->block<3, 1>(0, 3);
    std::vector<double> res(a.size()), kept;
    for (size_t i = 0; i < a.size(); ++i) {
      res[i] = (r * a[i] + t - b[i]).norm();
      if (w[i] > 0) kept.push_back(res[i]);
    }
    median = Median(kept);
    const double cutoff = std::max(3.0 * median, min_outlier_m);
    for (size_t i = 0; i < a.size(); ++i) w[i] = res[i] <= cutoff ? 1.0 : 0.0;
  }
  for (size_t i = 0; i < a.size(); ++i) (*keep)[i] = w[i] > 0;
  return median;
}

// The second-largest standard deviation of a point set: how far it is from a line.
double SpreadOffLine(const std::vector<Eigen::Vector3d>& p) {
  if (p.size() < 3) return 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& x : p) mean += x;
  mean /= static_cast<double>(p.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& x : p) cov += (x - mean) * (x - mean).transpose();
  cov /= static_cast<double>(p.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  return std::sqrt(std::max(es.eigenvalues()(1), 0.0));
}

struct Observation {
  int sensor;
  double time_us;  // own clock, relative to the reference's first timestamp
  Eigen::Vector3d centre;
  double sigma;
  bool used;
};

}  // namespace

Eigen::Vector3d CatmullRom(const std::vector<Eigen::Vector3d>& knots, double t0, double period, double t,
                           Eigen::Vector3d* derivative) {
  VOXMOCAP_CHECK(knots.size() >= 2, "CatmullRom: need at least 2 knots");
  int idx[4];
  double u, w[4], dw[4];
  Locate(static_cast<int>(knots.size()), t0, period, t, idx, &u);
  Basis(u, w, dw);
  Eigen::Vector3d x = Eigen::Vector3d::Zero(), dx = Eigen::Vector3d::Zero();
  for (int j = 0; j < 4; ++j) {
    x += w[j] * knots[idx[j]];
    dx += dw[j] * knots[idx[j]];
  }
  if (derivative) *derivative = dx / period;
  return x;
}

TrackRegistration RegisterTracks(const std::vector<BallTrack>& tracks, const TrackRegistrationConfig& c) {
  c.Validate();
  const int num_sensors = static_cast<int>(tracks.size());
  VOXMOCAP_CHECK(num_sensors >= 2, "registration: need tracks of at least 2 sensors, got " << num_sensors);
  VOXMOCAP_CHECK(c.reference >= 0 && c.reference < num_sensors,
                 "registration: reference " << c.reference << " outside 0.." << num_sensors - 1);
  auto label = [&](int s) {
    return "sensor '" + (tracks[s].name.empty() ? std::to_string(s) : tracks[s].name) + "'";
  };
  for (int s = 0; s < num_sensors; ++s) {
    const BallTrack& tr = tracks[s];
    VOXMOCAP_CHECK(tr.timestamps_us.size() == tr.centres_m.size(),
                   label(s) << ": " << tr.timestamps_us.size() << " timestamps for " << tr.centres_m.size()
                            << " centres");
    VOXMOCAP_CHECK(static_cast<int>(tr.centres_m.size()) >= c.min_common,
                   label(s) << ": the ball was found in " << tr.centres_m.size() << " frames (need at least "
                            << c.min_common << "): it never saw the ball, or the ball's radius is wrong");
    for (size_t i = 0; i < tr.centres_m.size(); ++i) {
      VOXMOCAP_CHECK(tr.centres_m[i].allFinite() && tr.centres_m[i].z() > 0,
                     label(s) << ": centre " << i << " is not finite or not in front of the camera");
      VOXMOCAP_CHECK(i == 0 || tr.timestamps_us[i] > tr.timestamps_us[i - 1],
                     label(s) << ": timestamps must increase (at " << i << ")");
    }
    VOXMOCAP_CHECK(SpreadOffLine(tr.centres_m) > 0.05,
                   label(s) << ": the ball's centres lie on a line (spread off it "
                            << SpreadOffLine(tr.centres_m) * 100
                            << " cm): move it through the volume in all directions, not along one path");
  }
  const int ref = c.reference;
  const double period = c.frame_period_us;
  const double base_us = static_cast<double>(tracks[ref].timestamps_us.front());
  std::vector<std::vector<double>> times(num_sensors);
  for (int s = 0; s < num_sensors; ++s) {
    for (int64_t t : tracks[s].timestamps_us) times[s].push_back(static_cast<double>(t) - base_us);
  }

  // 1. Closed form per sensor over a grid of time offsets.
  std::vector<Eigen::Matrix3d> rot(num_sensors, Eigen::Matrix3d::Identity());
  std::vector<Eigen::Vector3d> trans(num_sensors, Eigen::Vector3d::Zero());
  std::vector<double> offset(num_sensors, 0.0);
  std::vector<std::vector<uint8_t>> initial_use(num_sensors);
  const double max_gap = 2.5 * period;
  for (int s = 0; s < num_sensors; ++s) {
    initial_use[s].assign(tracks[s].centres_m.size(), 1);
    if (s == ref) continue;
    const int steps = c.estimate_time_offsets ? static_cast<int>(std::ceil(c.max_time_offset_us / (period / 4))) : 0;
    double best = std::numeric_limits<double>::infinity();
    int best_pairs = 0;
    for (int step = -steps; step <= steps; ++step) {
      const double delta = step * period / 4;
      std::vector<Eigen::Vector3d> a, b;
      std::vector<size_t> which;
      for (size_t i = 0; i < times[s].size(); ++i) {
        Eigen::Vector3d x;
        if (InterpolateLinear(times[ref], tracks[ref].centres_m, times[s][i] + delta, max_gap, &x)) {
          a.push_back(tracks[s].centres_m[i]);
          b.push_back(x);
          which.push_back(i);
        }
      }
      best_pairs = std::max(best_pairs, static_cast<int>(a.size()));
      if (static_cast<int>(a.size()) < c.min_common || SpreadOffLine(b) < 0.02) continue;
      Eigen::Matrix4d m;
      std::vector<uint8_t> keep;
      const double median = RobustAlign(a, b, c.min_outlier_m, &m, &keep);
      int kept = 0;
      for (uint8_t k : keep) kept += k;
      if (kept < c.min_common) continue;
      if (median < best) {
        best = median;
        rot[s] = m.block<3, 3>(0, 0);
        trans[s] = m.block<3, 1>(0, 3);
        offset[s] = delta;
        // Centres that the reference did not bracket get their verdict in the joint fit.
        for (size_t j = 0; j < which.size(); ++j) initial_use[s][which[j]] = keep[j];
      }
    }
    VOXMOCAP_CHECK(std::isfinite(best), label(s) << " shares at most " << best_pairs
                                                << " frames of the ball with the reference " << label(ref)
                                                << " (need at least " << c.min_common
                                                << " spread over the volume): no common view");
  }

  // 2. The joint problem. Observations and knots.
  std::vector<Observation> obs;
  for (int s = 0; s < num_sensors; ++s) {
    for (size_t i = 0; i < times[s].size(); ++i) {
      const double z = tracks[s].centres_m[i].z();
      obs.push_back({s, times[s][i], tracks[s].centres_m[i], c.sigma_m + c.sigma_per_m2 * z * z,
                     initial_use[s][i] != 0});
    }
  }
  double t_min = std::numeric_limits<double>::infinity(), t_max = -t_min;
  for (const auto& o : obs) {
    t_min = std::min(t_min, o.time_us + offset[o.sensor]);
    t_max = std::max(t_max, o.time_us + offset[o.sensor]);
  }
  // Knots on the reference's frame grid, with room for the offsets to move.
  const double margin = c.max_time_offset_us + 2 * period;
  const double t0 = std::floor((t_min - margin) / period) * period;
  const int num_knots = static_cast<int>(std::ceil((t_max + margin - t0) / period)) + 1;
  VOXMOCAP_CHECK(num_knots < 2000000, "registration: the tracks span too long a time");

  const int per_sensor = c.estimate_time_offsets ? 7 : 6;
  std::vector<int> slot(num_sensors, -1);
  int next = 0;
  for (int s = 0; s < num_sensors; ++s) {
    if (s != ref) slot[s] = next++;
  }
  const int knot_base = next * per_sensor;
  const int num_params = knot_base + 3 * num_knots;

  // Initial knots: the mean of the mapped centres within half a period, gaps filled linearly.
  std::vector<Eigen::Vector3d> knots(num_knots, Eigen::Vector3d::Zero());
  {
    std::vector<double> count(num_knots, 0);
    for (const auto& o : obs) {
      if (!o.used) continue;
      const double t = o.time_us + offset[o.sensor];
      const int k = static_cast<int>(std::lround((t - t0) / period));
      if (k < 0 || k >= num_knots) continue;
      knots[k] += rot[o.sensor] * o.centre + trans[o.sensor];
      count[k] += 1;
    }
    int last = -1;
    for (int k = 0; k < num_knots; ++k) {
      if (count[k] == 0) continue;
      knots[k] /= count[k];
      if (last < 0) {
        for (int j = 0; j < k; ++j) knots[j] = knots[k];
      } else {
        for (int j = last + 1; j < k; ++j) {
          const double u = static_cast<double>(j - last) / (k - last);
          knots[j] = (1 - u) * knots[last] + u * knots[k];
        }
      }
      last = k;
    }
    for (int j = last + 1; j < num_knots; ++j) knots[j] = knots[last];
  }

  const double accel_scale = 1.0 / (c.acceleration_sigma_mps2 * (period * 1e-6) * (period * 1e-6));
  using Triplet = Eigen::Triplet<double>;

  // Residuals (and the Jacobian when `triplets` is given) of the current state.
  // Huber weights `huber` (one per observation) scale the observation rows.
  auto evaluate = [&](const std::vector<Eigen::Matrix3d>& r, const std::vector<Eigen::Vector3d>& t,
                      const std::vector<double>& d, const std::vector<Eigen::Vector3d>& x,
                      const std::vector<double>& huber, Eigen::VectorXd* res, std::vector<Triplet>* triplets) {
    int used = 0;
    for (const auto& o : obs) used += o.used;
    res->resize(3 * used + 3 * std::max(num_knots - 2, 0));
    if (triplets) triplets->clear();
    int row = 0;
    for (size_t i = 0; i < obs.size(); ++i) {
      const Observation& o = obs[i];
      if (!o.used) continue;
      const double scale = std::sqrt(huber[i]) / o.sigma;
      int idx[4];
      double u, w[4], dw[4];
      Locate(num_knots, t0, period, o.time_us + d[o.sensor], idx, &u);
      Basis(u, w, dw);
      Eigen::Vector3d curve = Eigen::Vector3d::Zero(), velocity = Eigen::Vector3d::Zero();
      for (int j = 0; j < 4; ++j) {
        curve += w[j] * x[idx[j]];
        velocity += dw[j] * x[idx[j]];
      }
      velocity /= period;  // m per us
      const Eigen::Vector3d mapped = r[o.sensor] * o.centre + t[o.sensor];
      res->segment<3>(row) = scale * (mapped - curve);
      if (triplets) {
        const int q = slot[o.sensor];
        if (q >= 0) {
          const Eigen::Matrix3d jw = -scale * Skew(mapped - t[o.sensor]);
          for (int a = 0; a < 3; ++a) {
            for (int b = 0; b < 3; ++b) {
              triplets->emplace_back(row + a, q * per_sensor + b, jw(a, b));
            }
            triplets->emplace_back(row + a, q * per_sensor + 3 + a, scale);
            // The offset in milliseconds, so that its column is scaled like the others.
            if (c.estimate_time_offsets) triplets->emplace_back(row + a, q * per_sensor + 6, -scale * velocity(a) * 1e3);
          }
        }
        // Clamped indices may repeat: their weights add up in the sparse matrix.
        for (int j = 0; j < 4; ++j) {
          for (int a = 0; a < 3; ++a) triplets->emplace_back(row + a, knot_base + 3 * idx[j] + a, -scale * w[j]);
        }
      }
      row += 3;
    }
    for (int k = 1; k + 1 < num_knots; ++k) {
      res->segment<3>(row) = accel_scale * (x[k - 1] - 2 * x[k] + x[k + 1]);
      if (triplets) {
        for (int a = 0; a < 3; ++a) {
          triplets->emplace_back(row + a, knot_base + 3 * (k - 1) + a, accel_scale);
          triplets->emplace_back(row + a, knot_base + 3 * k + a, -2 * accel_scale);
          triplets->emplace_back(row + a, knot_base + 3 * (k + 1) + a, accel_scale);
        }
      }
      row += 3;
    }
  };

  // Distance of each observation to the curve at its time.
  auto distances = [&]() {
    std::vector<double> dist(obs.size());
    for (size_t i = 0; i < obs.size(); ++i) {
      const Observation& o = obs[i];
      const Eigen::Vector3d curve = CatmullRom(knots, t0, period, o.time_us + offset[o.sensor]);
      dist[i] = (rot[o.sensor] * o.centre + trans[o.sensor] - curve).norm();
    }
    return dist;
  };

  TrackRegistration out;
  std::vector<double> huber(obs.size(), 1.0);
  const double huber_k = 2.0;  // in sigmas (of the 3-vector's norm)
  for (int round = 0; round <= c.outlier_rounds; ++round) {
    double lambda = 1e-4;
    for (int it = 0; it < c.iterations; ++it) {
      // Huber weights from the current residuals.
      for (size_t i = 0; i < obs.size(); ++i) {
        const Observation& o = obs[i];
        const Eigen::Vector3d curve = CatmullRom(knots, t0, period, o.time_us + offset[o.sensor]);
        const double e = (rot[o.sensor] * o.centre + trans[o.sensor] - curve).norm() / o.sigma;
        huber[i] = e <= huber_k ? 1.0 : huber_k / e;
      }
      Eigen::VectorXd res;
      std::vector<Triplet> triplets;
      evaluate(rot, trans, offset, knots, huber, &res, &triplets);
      const double cost = res.squaredNorm();
      Eigen::SparseMatrix<double> jac(res.size(), num_params);
      jac.setFromTriplets(triplets.begin(), triplets.end());
      const Eigen::SparseMatrix<double> jt = jac.transpose();
      Eigen::SparseMatrix<double> h = jt * jac;
      const Eigen::VectorXd g = jt * res;
      bool improved = false;
      double new_cost = cost;
      for (int attempt = 0; attempt < 10 && !improved; ++attempt) {
        Eigen::SparseMatrix<double> damped = h;
        for (int p = 0; p < num_params; ++p) damped.coeffRef(p, p) += lambda * (h.coeff(p, p) + 1e-9);
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(damped);
        if (solver.info() != Eigen::Success) {
          lambda *= 10;
          continue;
        }
        const Eigen::VectorXd dx = solver.solve(-g);
        if (!dx.allFinite()) {
          lambda *= 10;
          continue;
        }
        std::vector<Eigen::Matrix3d> r2 = rot;
        std::vector<Eigen::Vector3d> t2 = trans, x2 = knots;
        std::vector<double> d2 = offset;
        for (int s = 0; s < num_sensors; ++s) {
          const int q = slot[s];
          if (q < 0) continue;
          r2[s] = ExpSo3(dx.segment<3>(q * per_sensor)) * rot[s];
          t2[s] += dx.segment<3>(q * per_sensor + 3);
          if (c.estimate_time_offsets) d2[s] += dx(q * per_sensor + 6) * 1e3;
        }
        for (int k = 0; k < num_knots; ++k) x2[k] += dx.segment<3>(knot_base + 3 * k);
        Eigen::VectorXd res2;
        evaluate(r2, t2, d2, x2, huber, &res2, nullptr);
        new_cost = res2.squaredNorm();
        if (new_cost < cost) {
          rot = r2;
          trans = t2;
          offset = d2;
          knots = x2;
          lambda = std::max(lambda / 3, 1e-9);
          improved = true;
        } else {
          lambda *= 4;
        }
      }
      ++out.iterations;
      if (!improved || cost - new_cost < 1e-10 * cost) break;
    }
    if (round == c.outlier_rounds) break;
    // Outliers: residuals far beyond the robust scale of the normalised residuals (the norm
    // of a 3-vector of unit Gaussians has median 1.54).
    const std::vector<double> dist = distances();
    std::vector<double> normalised;
    for (size_t i = 0; i < obs.size(); ++i) {
      if (obs[i].used) normalised.push_back(dist[i] / obs[i].sigma);
    }
    const double scale = std::max(Median(normalised) / 1.54, 1e-3);
    bool changed = false;
    for (size_t i = 0; i < obs.size(); ++i) {
      const bool keep = dist[i] <= std::max(c.min_outlier_m, c.outlier_sigmas * scale * obs[i].sigma);
      if (keep != obs[i].used) changed = true;
      obs[i].used = keep;
    }
    ++out.outlier_rounds;
    if (!changed) break;
  }

  const std::vector<double> dist = distances();
  out.sensors.resize(num_sensors);
  size_t i = 0;
  for (int s = 0; s < num_sensors; ++s) {
    SensorRegistration& reg = out.sensors[s];
    reg.reference_from_camera.block<3, 3>(0, 0) = rot[s];
    reg.reference_from_camera.block<3, 1>(0, 3) = trans[s];
    reg.time_offset_us = offset[s];
    reg.num_observations = static_cast<int>(tracks[s].centres_m.size());
    std::vector<double> used;
    double sum2 = 0;
    for (size_t j = 0; j < tracks[s].centres_m.size(); ++j, ++i) {
      reg.residual_m.push_back(dist[i]);
      reg.used.push_back(obs[i].used ? 1 : 0);
      if (obs[i].used) {
        used.push_back(dist[i]);
        sum2 += dist[i] * dist[i];
      }
    }
    reg.num_used = static_cast<int>(used.size());
    reg.rms_m = used.empty() ? 0 : std::sqrt(sum2 / used.size());
    reg.median_m = Median(used);
  }
  for (int k = 0; k < num_knots; ++k) out.track_times_us.push_back(t0 + k * period + base_us);
  out.track_m = knots;
  return out;
}

}  // namespace voxmocap
