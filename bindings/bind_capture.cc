// The sensor layer: OpenNI2 device listing, sources of synchronised frame sets (devices,
// .oni recordings, dataset folders), recording and .oni checks. Waiting for frames
// releases the GIL, in short steps so that Ctrl-C reaches Python.
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <sstream>

#include "bindings.h"
#include "voxmocap/capture/dataset_source.h"
#include "voxmocap/capture/openni_source.h"
#include "voxmocap/capture/recording.h"

namespace voxmocap::bindings {

using namespace pybind11::literals;
using namespace voxmocap::capture;

namespace {

constexpr int kWaitStepMs = 100;

// An attribute whose setter validates the whole struct with the new value before keeping
// it: a bad value is a ValueError naming the field, and the object stays as it was.
template <typename T, typename V>
void ValidatedField(py::class_<T>& c, const char* name, V T::*member, const char* doc) {
  c.def_property(
      name, [member](const T& o) { return o.*member; },
      [member](T& o, V value) {
        T changed = o;
        changed.*member = value;
        changed.Validate();
        o = changed;
      },
      doc);
}

SourceOptions OptionsOrDefault(const std::optional<SourceOptions>& options) {
  const SourceOptions o = options.value_or(SourceOptions{});
  o.Validate();
  return o;
}

std::string SyncRepr(const SyncConfig& c) {
  std::ostringstream s;
  s << "SyncConfig(tolerance_us=" << c.tolerance_us << ", max_wait_us=" << c.max_wait_us
    << ", frame_rate_hz=" << c.frame_rate_hz << ")";
  return s.str();
}

py::dict CountersDict(const SensorCounters& c) {
  return py::dict("received"_a = c.received, "gaps"_a = c.gaps, "delivered"_a = c.delivered, "dropped_queue"_a = c.dropped_queue,
                  "late"_a = c.late, "early"_a = c.early, "duplicate"_a = c.duplicate, "corrupt"_a = c.corrupt,
                  "missing"_a = c.missing, "absent_lost"_a = c.absent_lost, "losses"_a = c.losses,
                  "reconnects"_a = c.reconnects);
}

const char* StateName(SensorState s) {
  switch (s) {
    case SensorState::kLive:
      return "live";
    case SensorState::kLost:
      return "lost";
    case SensorState::kFinished:
      return "finished";
  }
  return "unknown";
}

// A frame set as Python sees it: the depth images moved into numpy arrays (no copy).
struct PyFrameSet {
  int64_t index = 0, timestamp_us = 0, spread_us = 0;
  std::vector<bool> present;
  py::list depth, timestamps_us, device_timestamps_us, frame_indices;
};

PyFrameSet ToPython(FrameSet&& set) {
  PyFrameSet out;
  out.index = set.index;
  out.timestamp_us = set.timestamp_us;
  out.spread_us = set.spread_us;
  out.present = set.present;
  for (size_t s = 0; s < set.frames.size(); ++s) {
    if (!set.present[s]) {
      out.depth.append(py::none());
      out.timestamps_us.append(py::none());
      out.device_timestamps_us.append(py::none());
      out.frame_indices.append(py::none());
      continue;
    }
    CapturedFrame& f = set.frames[s];
    out.timestamps_us.append(f.timestamp_us);
    out.device_timestamps_us.append(f.device_timestamp_us);
    out.frame_indices.append(f.frame_index);
    out.depth.append(ArrayFromVector(std::move(f.depth_mm), {f.height, f.width}));
  }
  return out;
}

// Next() in GIL-free steps; Python signals (Ctrl-C) are checked between them.
std::optional<FrameSet> NextFrameSet(Source& source, int timeout_ms) {
  int waited = 0;
  while (true) {
    const int step = timeout_ms < 0 ? kWaitStepMs : std::min(kWaitStepMs, timeout_ms - waited);
    std::optional<FrameSet> set;
    bool finished = false;
    {
      py::gil_scoped_release release;
      set = source.Next(std::max(step, 0));
      finished = !set && source.finished();
    }
    if (set || finished) return set;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    waited += step;
    if (timeout_ms >= 0 && waited >= timeout_ms) return std::nullopt;
  }
}

class PyRecording {
 public:
  PyRecording(Source& source, const std::string& folder) : recording_(std::make_unique<Recording>(source, folder)) {}
  py::dict Stop() {
    if (!recording_) return last_;
    RecordingInfo info;
    {
      py::gil_scoped_release release;
      info = recording_->Stop();
    }
    py::list sensors;
    for (const auto& s : info.sensors) {
      sensors.append(py::dict("name"_a = s.name, "file"_a = s.file, "uri"_a = s.uri, "serial"_a = s.serial,
                              "frames"_a = s.frames));
    }
    last_ = py::dict("folder"_a = recording_->folder(), "start_time_utc"_a = info.start_time_utc,
                     "complete"_a = info.complete, "sensors"_a = sensors);
    recording_.reset();
    return last_;
  }

 private:
  std::unique_ptr<Recording> recording_;
  py::dict last_;
};

}  // namespace

void BindCapture(py::module_& m) {
  py::class_<SyncConfig> sync(m, "SyncConfig",
                              "How frames are grouped into frame sets by time (synchroniser.h). Setting an "
                              "attribute validates it (ValueError naming the field).");
  sync.def(py::init([](int64_t tolerance_us, int64_t max_wait_us, double frame_rate_hz) {
             SyncConfig c;
             c.tolerance_us = tolerance_us;
             c.max_wait_us = max_wait_us;
             c.frame_rate_hz = frame_rate_hz;
             c.Validate();
             return c;
           }),
           py::kw_only(), "tolerance_us"_a = SyncConfig{}.tolerance_us, "max_wait_us"_a = SyncConfig{}.max_wait_us,
           "frame_rate_hz"_a = SyncConfig{}.frame_rate_hz);
  ValidatedField(sync, "tolerance_us", &SyncConfig::tolerance_us,
                 "Frames within this of a set's earliest one belong to it; 0 = half a frame period.");
  ValidatedField(sync, "max_wait_us", &SyncConfig::max_wait_us,
                 "How long a set waits for a live sensor with nothing queued; 0 = two frame periods.");
  ValidatedField(sync, "frame_rate_hz", &SyncConfig::frame_rate_hz, "The frame period the defaults derive from.");
  sync.def("__repr__", &SyncRepr);

  py::class_<SourceOptions> options(m, "SourceOptions",
                                    "What every opener of a CaptureSource takes (source.h). Setting an attribute "
                                    "validates it (ValueError naming the field).");
  options.def(py::init([](int queue_capacity, bool drop_oldest, int lost_timeout_ms, bool reconnect,
                          int reconnect_interval_ms, double playback_speed, bool paused,
                          std::optional<SyncConfig> sync) {
                SourceOptions o;
                o.queue_capacity = queue_capacity;
                o.drop_oldest = drop_oldest;
                o.lost_timeout_ms = lost_timeout_ms;
                o.reconnect = reconnect;
                o.reconnect_interval_ms = reconnect_interval_ms;
                o.playback_speed = playback_speed;
                o.paused = paused;
                if (sync) o.sync = *sync;
                o.Validate();
                return o;
              }),
              py::kw_only(), "queue_capacity"_a = SourceOptions{}.queue_capacity,
              "drop_oldest"_a = SourceOptions{}.drop_oldest, "lost_timeout_ms"_a = SourceOptions{}.lost_timeout_ms,
              "reconnect"_a = SourceOptions{}.reconnect,
              "reconnect_interval_ms"_a = SourceOptions{}.reconnect_interval_ms,
              "playback_speed"_a = SourceOptions{}.playback_speed, "paused"_a = SourceOptions{}.paused,
              "sync"_a = py::none());
  ValidatedField(options, "queue_capacity", &SourceOptions::queue_capacity, "Frames a sensor, waiting to be grouped.");
  ValidatedField(options, "drop_oldest", &SourceOptions::drop_oldest,
                 "A full queue drops its oldest frame; else the reader waits for room.");
  ValidatedField(options, "lost_timeout_ms", &SourceOptions::lost_timeout_ms,
                 "A live sensor that delivers nothing this long is lost.");
  ValidatedField(options, "reconnect", &SourceOptions::reconnect, "Reopen a lost device in the background.");
  ValidatedField(options, "reconnect_interval_ms", &SourceOptions::reconnect_interval_ms,
                 "Time between reconnection attempts.");
  ValidatedField(options, "playback_speed", &SourceOptions::playback_speed,
                 "Files and simulated devices: -1 one frame per read, 0 fastest, > 0 real time times this, NaN "
                 "leaves the device's own.");
  ValidatedField(options, "paused", &SourceOptions::paused,
                 "The readers wait for CaptureSource.start() or the first next(), so that a recording started "
                 "meanwhile gets the first frame.");
  // A reference into the options, so that options.sync.tolerance_us = ... changes them (and
  // SyncConfig's own setters validate it).
  options.def_property(
      "sync", [](SourceOptions& o) -> SyncConfig& { return o.sync; },
      [](SourceOptions& o, const SyncConfig& sync) {
        sync.Validate();
        o.sync = sync;
      },
      py::return_value_policy::reference_internal, "The synchroniser's settings (SyncConfig).");
  options.def("__repr__", [](const SourceOptions& o) {
    std::ostringstream s;
    s << "SourceOptions(queue_capacity=" << o.queue_capacity << ", drop_oldest=" << (o.drop_oldest ? "True" : "False")
      << ", lost_timeout_ms=" << o.lost_timeout_ms << ", reconnect=" << (o.reconnect ? "True" : "False")
      << ", reconnect_interval_ms=" << o.reconnect_interval_ms << ", paused=" << (o.paused ? "True" : "False")
      << ", playback_speed=";
    if (std::isnan(o.playback_speed)) {
      s << "nan";
    } else {
      s << o.playback_speed;
    }
    s << ", sync=" << SyncRepr(o.sync) << ")";
    return s.str();
  });

  py::class_<DeviceInfo>(m, "CaptureDevice", "A device OpenNI2 sees.")
      .def_readonly("uri", &DeviceInfo::uri)
      .def_readonly("vendor", &DeviceInfo::vendor)
      .def_readonly("name", &DeviceInfo::name)
      .def_readonly("serial", &DeviceInfo::serial)
      .def_readonly("usb_vendor_id", &DeviceInfo::usb_vendor_id)
      .def_readonly("usb_product_id", &DeviceInfo::usb_product_id)
      .def("__repr__", [](const DeviceInfo& d) { return "CaptureDevice('" + d.uri + "', serial='" + d.serial + "')"; });

  m.def(
      "list_capture_devices",
      [] {
        py::gil_scoped_release release;
        return ListDevices();
      },
      "Every device OpenNI2 sees (its drivers loaded from OpenNI2's driver folder), in enumeration order. "
      "RuntimeError when OpenNI2 cannot start.");

  py::class_<PyFrameSet>(m, "FrameSet",
                         "Synchronised frames: per rig sensor a (H, W) uint16 depth array (mm, owned by the "
                         "set, no copy) or None where the sensor is absent.")
      .def_readonly("index", &PyFrameSet::index)
      .def_readonly("timestamp_us", &PyFrameSet::timestamp_us, "The earliest member's time (rig clock).")
      .def_readonly("spread_us", &PyFrameSet::spread_us, "Latest minus earliest member time.")
      .def_readonly("present", &PyFrameSet::present)
      .def_readonly("depth", &PyFrameSet::depth)
      .def_readonly("timestamps_us", &PyFrameSet::timestamps_us, "Per sensor: device time + time_offset_us.")
      .def_readonly("device_timestamps_us", &PyFrameSet::device_timestamps_us)
      .def_readonly("frame_indices", &PyFrameSet::frame_indices)
      .def_property_readonly("complete", [](const PyFrameSet& s) {
        for (bool p : s.present) {
          if (!p) return false;
        }
        return true;
      });

  py::class_<PyRecording>(m, "CaptureRecording", "An .oni recording in progress (see CaptureSource.record).")
      .def("stop", &PyRecording::Stop, "Closes every .oni file and completes recording.json; returns what it holds.");

  py::class_<Source>(m, "CaptureSource", "Synchronised frame sets from devices, a recording or a dataset folder.")
      .def("next", [](Source& s, int timeout_ms) -> py::object {
             auto set = NextFrameSet(s, timeout_ms);
             if (!set) return py::none();
             return py::cast(ToPython(std::move(*set)));
           },
           "timeout_ms"_a = -1,
           "The next FrameSet, or None on timeout or at the end (see finished). The GIL is released while waiting.")
      .def("__iter__", [](Source& s) -> Source& { return s; })
      .def("__next__", [](Source& s) {
        auto set = NextFrameSet(s, -1);
        if (!set) throw py::stop_iteration();
        return ToPython(std::move(*set));
      })
      .def("start", &Source::Start, "Starts the readers of a source opened with options.paused (next() does too).")
      .def_property_readonly("started", &Source::started)
      .def_property_readonly("finished", &Source::finished)
      .def_property_readonly("rig", &Source::rig)
      .def_property_readonly("description", &Source::description)
      .def("close", [](Source& s) {
        py::gil_scoped_release release;
        s.Close();
      })
      .def("__enter__", [](Source& s) -> Source& { return s; })
      .def("__exit__", [](Source& s, py::args) {
        py::gil_scoped_release release;
        s.Close();
      })
      .def("counters", [](const Source& s) {
        py::list out;
        for (const auto& c : s.counters()) out.append(CountersDict(c));
        return out;
      }, "Per sensor: what came in and what became of it (frames.h).")
      .def("events", [](const Source& s) {
        py::list out;
        for (const auto& e : s.events()) {
          out.append(py::dict("sensor"_a = s.rig().sensors[e.sensor].name, "kind"_a = EventKindName(e.kind),
                              "time_us"_a = e.time_us, "last_timestamp_us"_a = e.last_timestamp_us,
                              "detail"_a = e.detail));
        }
        return out;
      }, "Losses, recoveries, reconnections, ends and errors, with their times.")
      .def("states", [](const Source& s) {
        std::vector<std::string> out;
        for (auto st : s.states()) out.push_back(StateName(st));
        return out;
      })
      .def("bindings", [](const Source& s) {
        py::list out;
        for (const auto& b : s.bindings()) {
          out.append(py::dict("sensor"_a = b.sensor, "uri"_a = b.uri, "serial"_a = b.serial, "how"_a = b.how,
                              "horizontal_fov_rad"_a = b.horizontal_fov_rad, "vertical_fov_rad"_a = b.vertical_fov_rad));
        }
        return out;
      }, "Which device or file feeds each rig sensor.")
      .def_property_readonly("cpu_seconds", &Source::cpu_seconds,
                             "CPU time of this layer so far (readers and the consumer inside next).")
      .def("record", [](Source& s, const std::string& folder) { return std::make_unique<PyRecording>(s, folder); },
           "folder"_a, py::keep_alive<0, 1>(),
           "Starts recording every sensor into folder/<sensor>.oni with rig.json and recording.json (devices "
           "only): from the next frame each device sends, or on a source opened paused and not yet started, from "
           "its first.");

  m.def(
      "open_devices",
      [](const Rig& rig, const std::optional<SourceOptions>& options) {
        const SourceOptions o = OptionsOrDefault(options);
        py::gil_scoped_release release;
        return OpenDevices(rig, o);
      },
      "rig"_a, "options"_a = py::none(),
      "Opens the OpenNI2 devices of a rig: a sensor's `device` (serial or URI) picks its device, the others take "
      "the rest in enumeration order (printed). ValueError naming a device no one has; RuntimeError for device "
      "failures. options: SourceOptions (None: the defaults).");
  m.def(
      "open_oni_files",
      [](const Rig& rig, const std::vector<std::string>& paths, const std::optional<SourceOptions>& options) {
        const SourceOptions o = OptionsOrDefault(options);
        py::gil_scoped_release release;
        return OpenOniFiles(rig, paths, o);
      },
      "rig"_a, "paths"_a, "options"_a = py::none(),
      "Plays one .oni file a rig sensor through OpenNI2's file player (checked first: RuntimeError names a "
      "truncated or damaged file). options: SourceOptions (None: the defaults).");
  m.def(
      "open_recording",
      [](const std::string& folder, const std::optional<SourceOptions>& options) {
        const SourceOptions o = OptionsOrDefault(options);
        py::gil_scoped_release release;
        return OpenRecording(folder, o);
      },
      "folder"_a, "options"_a = py::none(),
      "Plays a recording folder (recording.json, rig.json, one .oni a sensor); its frame rate overrides "
      "options.sync.frame_rate_hz. options: SourceOptions (None: the defaults).");
  m.def(
      "open_dataset_source",
      [](const std::string& folder, const std::string& sequence, const std::optional<SourceOptions>& options) {
        const SourceOptions o = OptionsOrDefault(options);
        py::gil_scoped_release release;
        return OpenDataset(folder, sequence, o);
      },
      "folder"_a, "sequence"_a = "", "options"_a = py::none(),
      "Plays a dataset folder's sequence ('' = the first) through the same synchroniser; nothing is dropped. "
      "options: SourceOptions (None: the defaults).");

  m.def(
      "inspect_oni_file",
      [](const std::string& path) {
        OniFileCheck c;
        {
          py::gil_scoped_release release;
          c = InspectOniFile(path);
        }
        return py::dict("sound"_a = c.sound, "frames"_a = c.frames, "sound_bytes"_a = c.sound_bytes,
                        "file_bytes"_a = c.file_bytes, "problem"_a = c.problem);
      },
      "path"_a, "Walks an .oni file's records: sound or not, whole frames, where it breaks off.");
  m.def(
      "write_oni_sound_prefix",
      [](const std::string& path, const std::string& out) {
        py::gil_scoped_release release;
        return WriteOniSoundPrefix(path, out);
      },
      "path"_a, "out"_a,
      "Writes the whole frames of a cut-off or damaged .oni file to out as a file OpenNI2 plays (an end "
      "record, the header's node count); returns how many. RuntimeError naming the file when none is whole.");
}

}  // namespace voxmocap::bindings
