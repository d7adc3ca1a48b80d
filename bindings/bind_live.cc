// voxmocap._core.run_capture: the live capture loop of voxmocap-capture (live/), run from
// Python with the GIL released; Ctrl-C and SIGTERM handlers of Python stop it cleanly.
#include <atomic>
#include <mutex>
#include <optional>

#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "voxmocap/live/capture_session.h"
#include "voxmocap/live/summary_json.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;

namespace {

py::dict StatusDict(const live::LiveStatus& s) {
  py::dict d;
  d["line"] = live::FormatStatusLine(s);
  d["elapsed_s"] = s.elapsed_s;
  d["sensors"] = s.sensors;
  d["input_fps"] = s.input_fps;
  d["output_fps"] = s.output_fps;
  d["latency_median_ms"] = s.latency_median_ms;
  d["latency_p99_ms"] = s.latency_p99_ms;
  d["processed"] = s.processed;
  d["skipped"] = s.skipped;
  d["light_heading"] = s.light_heading;
  d["incomplete"] = s.incomplete;
  d["lost_sensors"] = s.lost_sensors;
  d["warnings"] = s.warnings;
  return d;
}

// A processed frame set for a Python viewer: depths copied (None where a sensor is missing)
// and per person the joints and, when kept, its voxels' world centres and most likely parts.
py::tuple FrameSetArgs(const live::LiveFrameSet& f) {
  py::list depths;
  for (size_t s = 0; s < f.depths->size(); ++s) {
    const DepthView& d = (*f.depths)[s];
    if (!(*f.present)[s] || d.data == nullptr) {
      depths.append(py::none());
      continue;
    }
    std::vector<uint16_t> copy(d.data, d.data + static_cast<size_t>(d.width) * d.height);
    depths.append(ArrayFromVector(std::move(copy), {d.height, d.width}));
  }
  py::list persons;
  for (const PersonSkeleton& p : f.result->skeletons) {
    std::vector<double> joints(3 * kNumJoints);
    std::vector<uint8_t> found(kNumJoints);
    std::vector<double> confidence(kNumJoints);
    for (int j = 0; j < kNumJoints; ++j) {
      for (int a = 0; a < 3; ++a) joints[3 * j + a] = p.joints[j].position_m[a];
      found[j] = p.joints[j].found;
      confidence[j] = p.joints[j].confidence;
    }
    py::dict d;
    d["id"] = p.person_id;
    d["joints_m"] = ArrayFromVector(std::move(joints), {kNumJoints, 3});
    d["found"] = ArrayFromVector(std::move(found), {kNumJoints}).attr("astype")("bool");
    d["confidence"] = ArrayFromVector(std::move(confidence), {kNumJoints});
    d["voxel_centres_m"] = py::none();
    d["voxel_parts"] = py::none();
    if (p.turned_carving && p.posteriors.size() == static_cast<size_t>(p.turned_carving->NumOccupied()) * kNumParts) {
      const CarveResult& c = *p.turned_carving;
      const int64_t n = c.NumOccupied();
      std::vector<float> centres(3 * n);
      std::vector<uint8_t> parts(n);
      for (int64_t v = 0; v < n; ++v) {
        const Eigen::Vector3d w =
            FromTurned(c.grid.Centre(c.indices[3 * v], c.indices[3 * v + 1], c.indices[3 * v + 2]), p.heading);
        for (int a = 0; a < 3; ++a) centres[3 * v + a] = static_cast<float>(w[a]);
        const float* row = &p.posteriors[v * kNumParts];
        parts[v] = static_cast<uint8_t>(std::max_element(row, row + kNumParts) - row);
      }
      d["voxel_centres_m"] = ArrayFromVector(std::move(centres), {static_cast<py::ssize_t>(n), 3});
      d["voxel_parts"] = ArrayFromVector(std::move(parts), {static_cast<py::ssize_t>(n)});
      d["voxel_size_m"] = c.grid.voxel_size_m;
    }
    persons.append(d);
  }
  return py::make_tuple(f.frame, f.timestamp_us, depths, persons);
}

}  // namespace

void BindLive(py::module_& m) {
  m.def(
      "run_capture",
      [](const std::string& model, const std::string& rig, const std::string& source, const std::string& sequence,
         const std::string& background, const std::string& record, const std::string& out, const std::string& udp,
         double seconds, int64_t max_frame_sets, bool realtime, double voxel_size_m, int threads,
         int status_interval_ms, std::optional<py::function> on_status, std::optional<py::function> on_log,
         std::optional<py::function> on_line, std::optional<py::function> on_frame_set, bool keep_voxels,
         int pipeline_workers, const std::string& heading_search) {
        live::CaptureSessionOptions o;
        o.model_path = model;
        o.rig_path = rig;
        o.source = source;
        o.sequence = sequence;
        o.background = background;
        o.record_folder = record;
        o.realtime = realtime;
        o.voxel_size_m = voxel_size_m;
        o.threads = threads;
        o.keep_voxels = keep_voxels;
        o.loop.out_path = out;
        o.loop.udp = udp;
        o.loop.seconds = seconds;
        o.loop.max_frame_sets = max_frame_sets;
        o.loop.status_interval_ms = status_interval_ms;
        o.loop.pipeline_workers = pipeline_workers;
        o.loop.heading_search = live::ParseHeadingSearch(heading_search);

        // Called on this thread with the GIL released: Python's signal handlers run here
        // (KeyboardInterrupt from Ctrl-C, or a SIGTERM handler that raises), and end the loop.
        // on_line runs on the loop's writer thread, the other callbacks on this one.
        std::atomic<bool> interrupted{false};
        std::mutex error_mutex;
        std::optional<py::error_already_set> callback_error;
        auto keep_error = [&](py::error_already_set& e) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!callback_error) callback_error = std::move(e);
          interrupted = true;
        };
        if (on_line) {
          o.loop.on_line = [&](const std::string& line) {
            if (interrupted) return;
            py::gil_scoped_acquire gil;
            try {
              (*on_line)(line);
            } catch (py::error_already_set& e) {
              keep_error(e);
            }
          };
        }
        if (on_frame_set) {
          o.loop.on_frame_set = [&](const live::LiveFrameSet& f) {
            if (interrupted) return;
            py::gil_scoped_acquire gil;
            try {
              (*on_frame_set)(*FrameSetArgs(f));
            } catch (py::error_already_set& e) {
              keep_error(e);
            }
          };
        }
        auto stop = [&]() {
          if (interrupted) return true;
          py::gil_scoped_acquire gil;
          if (PyErr_CheckSignals() != 0) {
            PyErr_Clear();
            interrupted = true;
          }
          return interrupted.load();
        };
        auto log = [&](const std::string& line) {
          if (!on_log) return;
          py::gil_scoped_acquire gil;
          try {
            (*on_log)(line);
          } catch (py::error_already_set& e) {
            keep_error(e);
          }
        };
        auto status = [&](const live::LiveStatus& s) {
          if (!on_status) return;
          py::gil_scoped_acquire gil;
          try {
            (*on_status)(StatusDict(s));
          } catch (py::error_already_set& e) {
            keep_error(e);
          }
        };
        std::string summary;
        {
          py::gil_scoped_release release;
          live::CaptureSession session(o, log, stop);
          summary = live::SummaryToJson(session.Run(stop, status));
        }
        if (callback_error) throw std::move(*callback_error);
        py::dict d = py::module_::import("json").attr("loads")(summary);
        if (interrupted.load()) d["stop_reason"] = "stop requested";
        return d;
      },
      "model"_a, "rig"_a = "", "source"_a = "devices", "sequence"_a = "", "background"_a = "", "record"_a = "",
      "out"_a = "", "udp"_a = "", "seconds"_a = 0.0, "max_frame_sets"_a = 0, "realtime"_a = true,
      "voxel_size_m"_a = 0.0, "threads"_a = 0, "status_interval_ms"_a = 1000, "on_status"_a = py::none(),
      "on_log"_a = py::none(), "on_line"_a = py::none(), "on_frame_set"_a = py::none(), "keep_voxels"_a = false,
      "pipeline_workers"_a = 2, "heading_search"_a = "adaptive",
      "Live capture, as voxmocap-capture runs it (its --help says what each option means): frame sets from "
      "'devices', a recording folder or a dataset folder, one skeleton line each to `out` (JSON Lines) and/or "
      "`udp` (host:port). on_status(dict) is called once a status interval with the status line and its figures, "
      "on_log(str) with the set-up messages, on_line(str) with each skeleton line (from another thread; it "
      "counts as an output, so a viewer alone needs neither file nor UDP), on_frame_set(frame, timestamp_us, "
      "depths, persons) with each processed frame set on the pipeline thread, which waits for it (depths: per "
      "rig sensor a copied (H, W) uint16 array or None where missing; persons: dicts of id, joints_m, found, "
      "confidence, and with keep_voxels the voxels' world centres, most likely parts and voxel size, else "
      "None). A callback that raises stops the "
      "capture and its exception is raised here. Ctrl-C stops it cleanly. Returns the summary (the --summary-json "
      "object). ValueError/RuntimeError before capture for a bad model, rig, source or output.");
}

}  // namespace voxmocap::bindings
