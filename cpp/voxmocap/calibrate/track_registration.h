// Registration of the sensors from the tracks of the calibration ball: every sensor's
// centres (its camera frame, its own clock) are brought onto the reference sensor's frame
// and clock. A closed-form rigid alignment (Kabsch / Umeyama without scale) per sensor over
// a grid of time offsets starts it; one joint non-linear least-squares problem then refines
// every pose and time offset together with the fused track (a Catmull-Rom curve with one
// knot a frame period, so a sensor's centre is compared with the track at its own sub-frame
// time), rejecting outliers (false detections) in rounds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace voxmocap {

struct BallTrack {
  std::string name;                       // the sensor's name, for messages
  std::vector<int64_t> timestamps_us;     // the sensor's own clock, increasing
  std::vector<Eigen::Vector3d> centres_m; // the ball's centre in the sensor's camera frame
};

struct TrackRegistrationConfig {
  int reference = 0;
  // Spacing of the fused track's knots: the frame period.
  double frame_period_us = 1e6 / 30.0;
  bool estimate_time_offsets = true;
  // The initial search covers offsets within +-max_time_offset_us, in quarter periods.
  double max_time_offset_us = 100000;
  // Noise of a detected centre: sigma_m + sigma_per_m2 * z^2 (z: its depth).
  double sigma_m = 0.002;
  double sigma_per_m2 = 0.0008;
  // An observation whose residual exceeds max(min_outlier_m, outlier_sigmas * robust
  // scale * its sigma) is dropped; the problem is solved again, at most outlier_rounds times.
  double outlier_sigmas = 4.0;
  double min_outlier_m = 0.015;
  int outlier_rounds = 4;
  int iterations = 50;
  // A weak prior on the track's acceleration (m/s^2, one sigma): it only bridges frames
  // that no sensor saw.
  double acceleration_sigma_mps2 = 100.0;
  // Observations a sensor must share with the reference (after the time shift).
  int min_common = 8;

  void Validate() const;
};

struct SensorRegistration {
  Eigen::Matrix4d reference_from_camera = Eigen::Matrix4d::Identity();
  // Added to this sensor's timestamps to put them on the reference sensor's clock.
  double time_offset_us = 0;
  int num_observations = 0;
  int num_used = 0;  // observations kept (not outliers)
  // Distance (m) of every observation to the fused track at its time, after the fit.
  std::vector<double> residual_m;
  std::vector<uint8_t> used;
  double rms_m = 0;     // over the used observations
  double median_m = 0;  // over the used observations
};

struct TrackRegistration {
  std::vector<SensorRegistration> sensors;
  // The fused track: knot times (reference clock, us) and positions (reference frame, m).
  std::vector<double> track_times_us;
  std::vector<Eigen::Vector3d> track_m;
  int iterations = 0;
  int outlier_rounds = 0;
};

// Throws std::invalid_argument naming the sensor and what is missing: a track with fewer
// than min_common centres, or one that shares too few frames with the reference.
TrackRegistration RegisterTracks(const std::vector<BallTrack>& tracks, const TrackRegistrationConfig& config);

// The rigid transform b_from_a minimising sum w_i |R a_i + t - b_i|^2 (Kabsch / Umeyama
// without scale; `weights` may be empty for all ones). Needs 3 non-collinear points.
Eigen::Matrix4d RigidAlign(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b,
                           const std::vector<double>& weights = {});

// The Catmull-Rom curve through uniform knots (knots[k] at time t0 + k * period), at time t,
// clamped to the first and last knot; `derivative` (optional) gets dX/dt.
Eigen::Vector3d CatmullRom(const std::vector<Eigen::Vector3d>& knots, double t0, double period, double t,
                           Eigen::Vector3d* derivative = nullptr);

}  // namespace voxmocap
