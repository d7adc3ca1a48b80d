// Calibration from a ball's tracks: ball detection, track registration, floor plane.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/calibrate/ball_detector.h"
#include "voxmocap/calibrate/floor_plane.h"
#include "voxmocap/calibrate/track_registration.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

void BindCalibrate(py::module_& m) {
  py::class_<BallDetectorConfig>(m, "BallDetectorConfig", "Finding the calibration ball in a depth image.")
      .def(py::init<>())
      .def_readwrite("radius_m", &BallDetectorConfig::radius_m)
      .def_readwrite("margin_m", &BallDetectorConfig::margin_m)
      .def_readwrite("margin_per_m2", &BallDetectorConfig::margin_per_m2)
      .def_readwrite("min_pixels", &BallDetectorConfig::min_pixels)
      .def_readwrite("threshold_m", &BallDetectorConfig::threshold_m)
      .def_readwrite("threshold_per_m2", &BallDetectorConfig::threshold_per_m2)
      .def_readwrite("max_sample_points", &BallDetectorConfig::max_sample_points)
      .def_readwrite("ransac_iterations", &BallDetectorConfig::ransac_iterations)
      .def_readwrite("radius_tolerance", &BallDetectorConfig::radius_tolerance)
      .def_readwrite("min_inlier_fraction", &BallDetectorConfig::min_inlier_fraction)
      .def_readwrite("min_inliers", &BallDetectorConfig::min_inliers)
      .def_readwrite("refine_iterations", &BallDetectorConfig::refine_iterations)
      .def_readwrite("tukey_sigmas", &BallDetectorConfig::tukey_sigmas)
      .def("validate", &BallDetectorConfig::Validate);

  m.def(
      "detect_balls",
      [](const Intrinsics& k, const py::object& depths, const py::object& background,
         const BallDetectorConfig& config) {
        config.Validate();
        k.Validate("detect_balls intrinsics");
        auto d = RequireArray<uint16_t>(depths, "depths", {-1, k.height, k.width});
        auto bg = RequireArray<uint16_t>(background, "background", {k.height, k.width});
        const py::ssize_t n = d.shape(0);
        std::vector<BallDetection> found(n);
        const size_t frame = static_cast<size_t>(k.width) * k.height;
        {
          py::gil_scoped_release release;
          std::string error;
#pragma omp parallel for schedule(dynamic)
          for (py::ssize_t i = 0; i < n; ++i) {
            try {
              found[i] = DetectBall(k, {d.data() + i * frame, k.width, k.height}, {bg.data(), k.width, k.height},
                                    config);
            } catch (const std::exception& e) {
#pragma omp critical
              error = e.what();
            }
          }
          if (!error.empty()) throw std::invalid_argument(error);
        }
        std::vector<double> centres(3 * n), rms(n), radius(n);
        std::vector<uint8_t> ok(n);
        std::vector<int32_t> points(n), inliers(n);
        for (py::ssize_t i = 0; i < n; ++i) {
          for (int a = 0; a < 3; ++a) centres[3 * i + a] = found[i].centre_m(a);
          ok[i] = found[i].found;
          points[i] = found[i].num_points;
          inliers[i] = found[i].num_inliers;
          rms[i] = found[i].rms_m;
          radius[i] = found[i].fitted_radius_m;
        }
        py::dict out;
        out["found"] = ArrayFromVector(std::move(ok), {n}).attr("astype")("bool");
        out["centre_m"] = ArrayFromVector(std::move(centres), {n, 3});
        out["num_points"] = ArrayFromVector(std::move(points), {n});
        out["num_inliers"] = ArrayFromVector(std::move(inliers), {n});
        out["rms_m"] = ArrayFromVector(std::move(rms), {n});
        out["fitted_radius_m"] = ArrayFromVector(std::move(radius), {n});
        return out;
      },
      "intrinsics"_a, "depths"_a, "background"_a, "config"_a = BallDetectorConfig{},
      "The ball in each of depths (N, H, W) uint16 against background (H, W) uint16, frames on the "
      "cores. Returns a dict of new arrays: found (N,) bool, centre_m (N, 3) camera frame, num_points, "
      "num_inliers (N,) int32, rms_m, fitted_radius_m (N,) float64.");

  m.def(
      "fit_sphere_fixed_radius",
      [](const py::object& points, const Eigen::Vector3d& start, double radius_m, double threshold_m) {
        auto p = RequireArray<double>(points, "points", {-1, 3});
        std::vector<Eigen::Vector3d> pts(p.shape(0));
        for (py::ssize_t i = 0; i < p.shape(0); ++i) pts[i] = {p.at(i, 0), p.at(i, 1), p.at(i, 2)};
        double rms = 0;
        int inliers = 0;
        const Eigen::Vector3d c = RefineSphere(pts, start, radius_m, threshold_m, 20, 3.0, &rms, &inliers);
        return py::make_tuple(c, rms, inliers);
      },
      "points"_a, "start"_a, "radius_m"_a, "threshold_m"_a,
      "Least-squares sphere of a known radius through points (N, 3): (centre, rms_m, num_inliers).");

  py::class_<TrackRegistrationConfig>(m, "TrackRegistrationConfig", "Registering the sensors from ball tracks.")
      .def(py::init<>())
      .def_readwrite("reference", &TrackRegistrationConfig::reference)
      .def_readwrite("frame_period_us", &TrackRegistrationConfig::frame_period_us)
      .def_readwrite("estimate_time_offsets", &TrackRegistrationConfig::estimate_time_offsets)
      .def_readwrite("max_time_offset_us", &TrackRegistrationConfig::max_time_offset_us)
      .def_readwrite("sigma_m", &TrackRegistrationConfig::sigma_m)
      .def_readwrite("sigma_per_m2", &TrackRegistrationConfig::sigma_per_m2)
      .def_readwrite("outlier_sigmas", &TrackRegistrationConfig::outlier_sigmas)
      .def_readwrite("min_outlier_m", &TrackRegistrationConfig::min_outlier_m)
      .def_readwrite("outlier_rounds", &TrackRegistrationConfig::outlier_rounds)
      .def_readwrite("iterations", &TrackRegistrationConfig::iterations)
      .def_readwrite("acceleration_sigma_mps2", &TrackRegistrationConfig::acceleration_sigma_mps2)
      .def_readwrite("min_common", &TrackRegistrationConfig::min_common)
      .def("validate", &TrackRegistrationConfig::Validate);

  py::class_<SensorRegistration>(m, "SensorRegistration", "One sensor's pose and clock against the reference.")
      .def_readonly("reference_from_camera", &SensorRegistration::reference_from_camera)
      .def_readonly("time_offset_us", &SensorRegistration::time_offset_us)
      .def_readonly("num_observations", &SensorRegistration::num_observations)
      .def_readonly("num_used", &SensorRegistration::num_used)
      .def_property_readonly("residual_m",
                             [](const SensorRegistration& s) {
                               return py::array_t<double>(s.residual_m.size(), s.residual_m.data());
                             })
      .def_property_readonly("used",
                             [](const SensorRegistration& s) {
                               return py::array_t<uint8_t>(s.used.size(), s.used.data()).attr("astype")("bool");
                             })
      .def_readonly("rms_m", &SensorRegistration::rms_m)
      .def_readonly("median_m", &SensorRegistration::median_m);

  py::class_<TrackRegistration>(m, "TrackRegistration", "Every sensor's registration and the fused track.")
      .def_readonly("sensors", &TrackRegistration::sensors)
      .def_property_readonly("track_times_us",
                             [](const TrackRegistration& r) {
                               return py::array_t<double>(r.track_times_us.size(), r.track_times_us.data());
                             })
      .def_property_readonly("track_m",
                             [](const TrackRegistration& r) {
                               py::array_t<double> a({static_cast<py::ssize_t>(r.track_m.size()), py::ssize_t{3}});
                               auto v = a.mutable_unchecked<2>();
                               for (size_t i = 0; i < r.track_m.size(); ++i) {
                                 for (int k = 0; k < 3; ++k) v(i, k) = r.track_m[i](k);
                               }
                               return a;
                             })
      .def_readonly("iterations", &TrackRegistration::iterations)
      .def_readonly("outlier_rounds", &TrackRegistration::outlier_rounds);

  m.def(
      "register_tracks",
      [](const py::list& tracks, const TrackRegistrationConfig& config) {
        std::vector<BallTrack> in;
        for (size_t s = 0; s < tracks.size(); ++s) {
          const std::string name = "tracks[" + std::to_string(s) + "]";
          if (!py::isinstance<py::tuple>(tracks[s]) || py::len(tracks[s]) != 3) {
            throw py::value_error(name + ": expected a tuple (name, timestamps_us, centres_m)");
          }
          const py::tuple t = tracks[s].cast<py::tuple>();
          BallTrack track;
          track.name = t[0].cast<std::string>();
          const py::array times = py::array::ensure(t[1]);
          const py::array centres = py::array::ensure(t[2]);
          if (!times || times.size() == 0 || !centres || centres.size() == 0) {
            // A sensor without a single centre: the engine's check names it.
            in.push_back(track);
            continue;
          }
          auto tt = RequireArray<int64_t>(times, name + ".timestamps_us", {-1});
          auto cc = RequireArray<double>(centres, name + ".centres_m", {tt.shape(0), 3});
          for (py::ssize_t i = 0; i < tt.shape(0); ++i) {
            track.timestamps_us.push_back(tt.at(i));
            track.centres_m.emplace_back(cc.at(i, 0), cc.at(i, 1), cc.at(i, 2));
          }
          in.push_back(std::move(track));
        }
        py::gil_scoped_release release;
        return RegisterTracks(in, config);
      },
      "tracks"_a, "config"_a = TrackRegistrationConfig{},
      "Registers [(name, timestamps_us (N,) int64, centres_m (N, 3) float64 camera frame)] to the "
      "reference sensor (config.reference): poses, time offsets, residuals, the fused track.");

  m.def("rigid_align", &RigidAlign, "a"_a, "b"_a, "weights"_a = std::vector<double>{},
        "b_from_a (4x4) minimising sum w |R a + t - b|^2 (Kabsch / Umeyama without scale).");

  py::class_<FloorConfig>(m, "FloorConfig", "Fitting the floor plane of the empty scene.")
      .def(py::init<>())
      .def_readwrite("max_tilt_deg", &FloorConfig::max_tilt_deg)
      .def_readwrite("threshold_m", &FloorConfig::threshold_m)
      .def_readwrite("threshold_per_m2", &FloorConfig::threshold_per_m2)
      .def_readwrite("ransac_iterations", &FloorConfig::ransac_iterations)
      .def_readwrite("pixel_stride", &FloorConfig::pixel_stride)
      .def_readwrite("min_inliers", &FloorConfig::min_inliers)
      .def("validate", &FloorConfig::Validate);

  py::class_<FloorPlane>(m, "FloorPlane", "A plane normal . p + offset_m = 0, normal towards up.")
      .def(py::init<>())
      .def_readwrite("normal", &FloorPlane::normal)
      .def_readwrite("offset_m", &FloorPlane::offset_m)
      .def_readonly("num_inliers", &FloorPlane::num_inliers)
      .def_readonly("rms_m", &FloorPlane::rms_m);

  m.def(
      "fit_floor_plane",
      [](const py::list& depths, const std::vector<Intrinsics>& intrinsics,
         const std::vector<Eigen::Matrix4d>& frame_from_camera, const Eigen::Vector3d& up_hint,
         const FloorConfig& config) {
        config.Validate();
        if (depths.size() != intrinsics.size() || depths.size() != frame_from_camera.size()) {
          throw py::value_error("fit_floor_plane: one depth image, intrinsics and pose a sensor");
        }
        std::vector<Eigen::Vector3d> points;
        std::vector<double> z;
        std::vector<py::array_t<uint16_t, py::array::c_style>> keep;
        for (size_t s = 0; s < depths.size(); ++s) {
          const Intrinsics& k = intrinsics[s];
          keep.push_back(RequireArray<uint16_t>(depths[s], "depths[" + std::to_string(s) + "]", {k.height, k.width}));
        }
        py::gil_scoped_release release;
        for (size_t s = 0; s < keep.size(); ++s) {
          const Intrinsics& k = intrinsics[s];
          BackProjectSubsampled(k, {keep[s].data(), k.width, k.height}, frame_from_camera[s], config.pixel_stride,
                                &points, &z);
        }
        return FitFloorPlane(points, z, up_hint, config);
      },
      "depths"_a, "intrinsics"_a, "frame_from_camera"_a, "up_hint"_a, "config"_a = FloorConfig{},
      "The floor plane (in the common frame) from every sensor's empty-scene depth (H, W) uint16, "
      "mapped by frame_from_camera (4x4 each); only planes facing up_hint are candidates.");

  m.def("world_from_floor", &WorldFromFloor, "floor"_a, "forward"_a, "centre"_a,
        "world_from_frame (4x4): Z the floor's normal, floor at 0, x = forward on the floor, origin "
        "under centre.");
}

}  // namespace voxmocap::bindings
