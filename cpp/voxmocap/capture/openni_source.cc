#include "voxmocap/capture/openni_source.h"

#include <OpenNI.h>

#include <algorithm>
#include <atomic>
#include <climits>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>

#include "voxmocap/capture/oni_writer.h"
#include "voxmocap/capture/recording.h"
#include "voxmocap/core/check.h"

namespace voxmocap::capture {

namespace {

std::mutex g_session_mutex;
int g_session_count = 0;

std::string OpenNIError() {
  const char* e = openni::OpenNI::getExtendedError();
  return (e && *e) ? std::string(e) : std::string("no details from OpenNI2");
}

std::string ReadSerial(openni::Device& device) {
  char serial[256] = {0};
  int size = sizeof(serial);
  if (!device.isPropertySupported(ONI_DEVICE_PROPERTY_SERIAL_NUMBER)) return "";
  if (device.getProperty(ONI_DEVICE_PROPERTY_SERIAL_NUMBER, serial, &size) != openni::STATUS_OK) return "";
  serial[sizeof(serial) - 1] = '\0';
  return serial;
}

// Streams paced by their reads (a file player, a device in manual pacing) send one frame a
// trigger, and waitForAnyStream triggers its stream's device every time it wakes without a
// frame. It wakes on any stream's frame in the process (each thread has one wake-up event),
// so readers of several such streams, waiting side by side, trigger each other's devices
// twice; a device then sends two frames at once and OpenNI2, which holds one frame a
// stream, drops the first. Their reads therefore take turns: a reader holds the turn from
// its trigger to its frame, so that no other paced frame can wake it meanwhile.
std::mutex g_paced_read_turn;

// Watches OpenNI2's unplug events for one URI.
class UnplugWatch : public openni::OpenNI::DeviceDisconnectedListener {
 public:
  void Watch(const std::string& uri) {
    std::lock_guard<std::mutex> lock(mutex_);
    uri_ = uri;
    unplugged_ = false;
  }
  bool unplugged() const { return unplugged_.load(); }
  void onDeviceDisconnected(const openni::DeviceInfo* info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (info != nullptr && uri_ == info->getUri()) unplugged_ = true;
  }

 private:
  std::mutex mutex_;
  std::string uri_;
  std::atomic<bool> unplugged_{false};
};

// One sensor read through OpenNI2: a device or a .oni file.
class OpenNIReader : public SensorReader {
 public:
  OpenNIReader(std::shared_ptr<OpenNISession> session, int sensor, const Sensor& rig_sensor,
               SensorBinding binding, bool is_file, const SourceOptions& options,
               int64_t file_timestamp_offset_us = 0, int file_frames = 0)
      : file_timestamp_offset_us_(file_timestamp_offset_us), file_frames_(file_frames),
        session_(std::move(session)),
        sensor_(sensor), rig_sensor_(rig_sensor), binding_(std::move(binding)), is_file_(is_file),
        options_(options) {
    openni::OpenNI::addDeviceDisconnectedListener(&unplug_);
    std::string error;
    // A source opened paused starts its streams when its readers start: a live device's
    // frames (and a simulated one's clock) begin when capture first reads, not while the
    // empty scene loads and the pipeline warms up.
    if (!Open(&error, !options_.paused)) {
      Teardown();
      openni::OpenNI::removeDeviceDisconnectedListener(&unplug_);
      throw std::runtime_error(error);
    }
  }

  ~OpenNIReader() override {
    StopRecording();
    Teardown();
    openni::OpenNI::removeDeviceDisconnectedListener(&unplug_);
  }

  SensorBinding binding() const override {
    std::lock_guard<std::mutex> lock(mutex_);
    return binding_;
  }

  void Run(Source& source) override;

  bool StartRecording(const std::string& path, std::string* error) override {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!stream_.isValid()) {
      *error = "sensor '" + rig_sensor_.name + "' has no open stream";
      return false;
    }
    if (writer_) {
      *error = "sensor '" + rig_sensor_.name + "' is already recording";
      return false;
    }
    OniDepthStream s;
    s.width = rig_sensor_.intrinsics.width;
    s.height = rig_sensor_.intrinsics.height;
    const int fps = stream_.getVideoMode().getFps();
    s.fps = fps > 0 ? fps : static_cast<int>(std::lround(options_.sync.frame_rate_hz));
    const int max_depth = stream_.getMaxPixelValue();
    s.max_depth = max_depth > 0 && max_depth <= 0xFFFF ? max_depth : 0xFFFF;
    s.horizontal_fov_rad = stream_.getHorizontalFieldOfView();
    s.vertical_fov_rad = stream_.getVerticalFieldOfView();
    s.mirrored = stream_.isPropertySupported(ONI_STREAM_PROPERTY_MIRRORING) && stream_.getMirroringEnabled();
    try {
      // From the next frame read on, Run() hands each frame to the writer.
      writer_ = std::make_shared<QueuedOniWriter>(path, s);
    } catch (const std::exception& e) {
      *error = "cannot record '" + rig_sensor_.name + "' to '" + path + "': " + e.what();
      return false;
    }
    return true;
  }

  int64_t StopRecording() override {
    std::shared_ptr<QueuedOniWriter> writer;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      writer.swap(writer_);
    }
    if (!writer) return -1;
    const QueuedOniWriter::Result r = writer->Close();
    if (!r.error.empty() || r.dropped > 0) {
      std::cerr << "capture: sensor '" << rig_sensor_.name << "': " << r.frames << " frames recorded, " << r.dropped
                << " left out" << (r.error.empty() ? "" : ": " + r.error) << "\n";
    }
    return r.first_timestamp_us;
  }

 private:
  // Opens the device and its depth stream, and starts the stream unless told not to.
  bool Open(std::string* error, bool start = true);
  bool StartStream(std::string* error);
  bool StartStreamLocked(std::string* error);  // under mutex_
  void Teardown();
  bool Reopen(Source& source);

  // A recording's times start at 0 (its first frame); this puts them back on the device's clock.
  const int64_t file_timestamp_offset_us_;
  // The frames a file holds (counted by InspectOniFile: OpenNI2's player does not say), so
  // that its end is known when its last frame is read.
  const int file_frames_;
  // OpenNI2 stays initialised until the stream and device are gone.
  std::shared_ptr<OpenNISession> session_;
  const int sensor_;
  const Sensor rig_sensor_;
  SensorBinding binding_;
  const bool is_file_;
  const SourceOptions options_;
  mutable std::mutex mutex_;
  openni::Device device_;
  openni::VideoStream stream_;
  // While recording: the sensor's .oni file, written on a thread of its own (the reader
  // only copies each frame into its queue). It outlives reconnections of the device.
  std::shared_ptr<QueuedOniWriter> writer_;
  UnplugWatch unplug_;
  int num_frames_ = 0;  // files (and non-looping simulated devices) say how many they hold
  bool paced_by_read_ = false;  // one frame per read: the reader may wait, nothing is lost
};

bool OpenNIReader::StartStream(std::string* error) {
  std::lock_guard<std::mutex> lock(mutex_);
  return StartStreamLocked(error);
}

bool OpenNIReader::StartStreamLocked(std::string* error) {
  if (stream_.start() != openni::STATUS_OK) {
    *error = "sensor '" + rig_sensor_.name + "' (" + binding_.uri + "): cannot start the depth stream: " + OpenNIError();
    return false;
  }
  return true;
}

bool OpenNIReader::Open(std::string* error, bool start) {
  std::lock_guard<std::mutex> lock(mutex_);
  const std::string& uri = binding_.uri;
  const std::string what = "sensor '" + rig_sensor_.name + "' (" + uri + ")";
  unplug_.Watch(uri);
  if (device_.open(uri.c_str()) != openni::STATUS_OK) {
    *error = what + ": cannot open: " + OpenNIError();
    return false;
  }
  if (!device_.hasSensor(openni::SENSOR_DEPTH)) {
    *error = what + ": has no depth sensor";
    return false;
  }
  if (!is_file_) {
    const std::string serial = ReadSerial(device_);
    if (!serial.empty()) binding_.serial = serial;
  }
  paced_by_read_ = false;
  if (device_.isPropertySupported(ONI_DEVICE_PROPERTY_PLAYBACK_SPEED)) {
    float speed = static_cast<float>(options_.playback_speed);
    if (!std::isnan(options_.playback_speed)) {
      device_.setProperty(ONI_DEVICE_PROPERTY_PLAYBACK_SPEED, speed);
    }
    // One frame a read (-1): the reader may wait for room and the synchroniser for it.
    paced_by_read_ = device_.getProperty(ONI_DEVICE_PROPERTY_PLAYBACK_SPEED, &speed) == openni::STATUS_OK && speed < 0;
  }
  if (is_file_ && device_.getPlaybackControl() != nullptr) {
    // With repeat off OpenNI2's player spins at the end of a file over its stream list
    // unlocked, and a stream destroyed then can crash it; with repeat on it waits to be
    // asked again. The frame count (file_frames_) says where the file ends.
    device_.getPlaybackControl()->setRepeatEnabled(file_frames_ > 0);
  }
  if (stream_.create(device_, openni::SENSOR_DEPTH) != openni::STATUS_OK) {
    *error = what + ": cannot create the depth stream: " + OpenNIError();
    return false;
  }
  const int width = rig_sensor_.intrinsics.width, height = rig_sensor_.intrinsics.height;
  if (!is_file_) {
    const int fps = static_cast<int>(std::lround(options_.sync.frame_rate_hz));
    const openni::SensorInfo& info = stream_.getSensorInfo();
    const auto& modes = info.getSupportedVideoModes();
    bool found = false;
    std::ostringstream offered;
    for (int i = 0; i < modes.getSize(); ++i) {
      const openni::VideoMode& m = modes[i];
      offered << " " << m.getResolutionX() << "x" << m.getResolutionY() << "@" << m.getFps() << "/"
              << static_cast<int>(m.getPixelFormat());
      if (m.getResolutionX() == width && m.getResolutionY() == height && m.getFps() == fps &&
          m.getPixelFormat() == openni::PIXEL_FORMAT_DEPTH_1_MM) {
        found = stream_.setVideoMode(m) == openni::STATUS_OK;
        break;
      }
    }
    if (!found) {
      *error = what + ": offers no depth mode " + std::to_string(width) + "x" + std::to_string(height) + "@" +
               std::to_string(fps) + " in millimetres (offers" + offered.str() + ")";
      return false;
    }
    if (stream_.isPropertySupported(ONI_STREAM_PROPERTY_MIRRORING)) stream_.setMirroringEnabled(false);
  }
  binding_.horizontal_fov_rad = stream_.getHorizontalFieldOfView();
  binding_.vertical_fov_rad = stream_.getVerticalFieldOfView();
  num_frames_ = 0;
  if (stream_.isPropertySupported(ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES)) {
    int n = 0;
    if (stream_.getProperty(ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES, &n) == openni::STATUS_OK) num_frames_ = n;
  }
  if (is_file_ && num_frames_ == 0) num_frames_ = file_frames_;
  return !start || StartStreamLocked(error);
}

void OpenNIReader::Teardown() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (stream_.isValid()) {
    stream_.stop();
    stream_.destroy();
  }
  if (device_.isValid()) device_.close();
}

// Finds the sensor's device again (by serial where known, else by URI) and reopens it.
bool OpenNIReader::Reopen(Source& source) {
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::string uri;
  for (int i = 0; i < list.getSize() && uri.empty(); ++i) {
    if (binding_.uri == list[i].getUri()) uri = list[i].getUri();
  }
  if (uri.empty() && !binding_.serial.empty()) {
    for (int i = 0; i < list.getSize() && uri.empty(); ++i) {
      openni::Device probe;
      if (probe.open(list[i].getUri()) == openni::STATUS_OK) {
        if (ReadSerial(probe) == binding_.serial) uri = list[i].getUri();
        probe.close();
      }
    }
  }
  if (uri.empty()) return false;
  Teardown();
  {
    std::lock_guard<std::mutex> lock(mutex_);
    binding_.uri = uri;
  }
  std::string error;
  if (!Open(&error)) {
    Teardown();
    source.ReportError(sensor_, "reconnection failed: " + error);
    return false;
  }
  return true;
}

void OpenNIReader::Run(Source& source) {
  const int width = rig_sensor_.intrinsics.width, height = rig_sensor_.intrinsics.height;
  const size_t expected_bytes = sizeof(uint16_t) * width * height;
  // A wait for a frame lasts this long: short enough to notice a loss or a stop soon.
  const int poll_ms = 100;
  auto last_frame = std::chrono::steady_clock::now();
  int last_index = 0;
  bool lost = false;
  auto next_retry = last_frame;
  source.SetBlocking(sensor_, paced_by_read_);
  std::unique_lock<std::mutex> turn(g_paced_read_turn, std::defer_lock);
  bool silent = false;  // marked lost, waiting on the open stream
  if (options_.paused) {
    std::string error;
    if (!StartStream(&error)) {
      source.ReportError(sensor_, error);
      source.MarkFinished(sensor_, error);
      return;
    }
  }
  while (!source.stopping()) {
    if (lost) {
      if (is_file_ || !options_.reconnect) {
        if (is_file_) {
          source.MarkFinished(sensor_, "the file delivers no more frames (ends early: truncated?)");
          return;
        }
        source.Sleep(poll_ms);
        continue;
      }
      const auto now = std::chrono::steady_clock::now();
      if (now < next_retry) {
        source.Sleep(std::min(poll_ms, options_.reconnect_interval_ms));
        continue;
      }
      next_retry = now + std::chrono::milliseconds(options_.reconnect_interval_ms);
      if (Reopen(source)) {
        lost = false;
        silent = false;
        last_index = 0;
        last_frame = std::chrono::steady_clock::now();
        source.SetBlocking(sensor_, paced_by_read_);
        source.MarkLive(sensor_, SensorEvent::Kind::kReconnected, "reopened " + binding().uri);
      }
      continue;
    }
    openni::VideoStream* streams[] = {&stream_};
    openni::VideoStream* no_stream[] = {nullptr};
    int ready = -1;
    bool got = false;
    if (!paced_by_read_) {
      got = openni::OpenNI::waitForAnyStream(streams, 1, &ready, poll_ms) == openni::STATUS_OK;
    } else if (silent) {
      // Marked lost, still open: look for a frame now and then, without the turn (a
      // silent stream must not hold the others up).
      source.Sleep(poll_ms);
      openni::OpenNI::waitForAnyStream(no_stream, 1, &ready, 0);
      got = openni::OpenNI::waitForAnyStream(streams, 1, &ready, 0) == openni::STATUS_OK;
    } else if (!turn.owns_lock()) {
      turn.lock();
      // This thread's wake-up event may still be set by frames read since its last wait: a
      // wait on no stream clears it, so that the wait below triggers once.
      openni::OpenNI::waitForAnyStream(no_stream, 1, &ready, 0);
      got = openni::OpenNI::waitForAnyStream(streams, 1, &ready, poll_ms) == openni::STATUS_OK;
    } else {
      // The trigger is out: wait for its frame without triggering again.
      got = openni::OpenNI::waitForAnyStream(no_stream, 1, &ready, poll_ms) == openni::STATUS_OK &&
            openni::OpenNI::waitForAnyStream(streams, 1, &ready, 0) == openni::STATUS_OK;
    }
    const auto now = std::chrono::steady_clock::now();
    if (!got) {
      const bool unplugged = unplug_.unplugged();
      if (unplugged || now - last_frame > std::chrono::milliseconds(options_.lost_timeout_ms)) {
        // A lost stream gives up its turn: the others go on without it.
        if (turn.owns_lock()) turn.unlock();
        if (unplugged) {
          lost = true;
          source.MarkLost(sensor_, "device unplugged");
        } else {
          lost = !is_file_ ? options_.reconnect : true;
          source.MarkLost(sensor_, "no frame for " + std::to_string(options_.lost_timeout_ms) + " ms");
          if (!lost) {  // keep waiting on the open stream
            last_frame = now;
            silent = true;
          }
        }
      }
      continue;
    }
    openni::VideoFrameRef frame;
    const bool read = stream_.readFrame(&frame) == openni::STATUS_OK && frame.isValid();
    if (turn.owns_lock()) turn.unlock();
    if (!read) continue;
    silent = false;
    last_frame = now;
    if (is_file_ && last_index > 0 && frame.getFrameIndex() <= last_index) {
      // The player repeats the file (see Open): its end went by unread.
      source.MarkFinished(sensor_, "end of file (" + std::to_string(last_index) + " frames read)");
      return;
    }
    if (last_index > 0 && frame.getFrameIndex() > last_index + 1) {
      source.CountGaps(sensor_, frame.getFrameIndex() - last_index - 1);
    }
    last_index = frame.getFrameIndex();
    const openni::VideoMode mode = frame.getVideoMode();
    if (mode.getPixelFormat() != openni::PIXEL_FORMAT_DEPTH_1_MM || frame.getWidth() != width ||
        frame.getHeight() != height || static_cast<size_t>(frame.getDataSize()) != expected_bytes ||
        frame.getStrideInBytes() != static_cast<int>(sizeof(uint16_t)) * width) {
      source.CountCorrupt(sensor_);
    } else {
      CapturedFrame out;
      out.sensor = sensor_;
      out.device_timestamp_us = static_cast<int64_t>(frame.getTimestamp()) + file_timestamp_offset_us_;
      out.timestamp_us = out.device_timestamp_us + rig_sensor_.time_offset_us;
      out.frame_index = frame.getFrameIndex();
      out.width = width;
      out.height = height;
      out.depth_mm.resize(static_cast<size_t>(width) * height);
      std::memcpy(out.depth_mm.data(), frame.getData(), expected_bytes);
      std::shared_ptr<QueuedOniWriter> writer;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        writer = writer_;
      }
      // Recorded before it is delivered: a frame the consumer has is in the file's queue.
      std::string problem;
      if (writer && !writer->Push(out.device_timestamp_us, out.depth_mm.data(), &problem) && !problem.empty()) {
        source.ReportError(sensor_, problem);
      }
      if (!source.Deliver(std::move(out))) return;
      // Time spent waiting for room in the queue is not the device's silence.
      last_frame = std::chrono::steady_clock::now();
    }
    if (num_frames_ > 0 && frame.getFrameIndex() >= num_frames_) {
      source.MarkFinished(sensor_, "end of " + std::string(is_file_ ? "file" : "stream") + " (" +
                                       std::to_string(num_frames_) + " frames)");
      return;
    }
  }
}

}  // namespace

OpenNISession::OpenNISession() {
  std::lock_guard<std::mutex> lock(g_session_mutex);
  if (g_session_count == 0) {
    VOXMOCAP_CHECK_IO(openni::OpenNI::initialize() == openni::STATUS_OK,
                      "OpenNI2 failed to initialise: " << OpenNIError());
  }
  ++g_session_count;
}

OpenNISession::~OpenNISession() {
  std::lock_guard<std::mutex> lock(g_session_mutex);
  if (--g_session_count == 0) openni::OpenNI::shutdown();
}

std::vector<DeviceInfo> ListDevices() {
  OpenNISession session;
  openni::Array<openni::DeviceInfo> list;
  openni::OpenNI::enumerateDevices(&list);
  std::vector<DeviceInfo> out;
  for (int i = 0; i < list.getSize(); ++i) {
    DeviceInfo d;
    d.uri = list[i].getUri();
    d.vendor = list[i].getVendor();
    d.name = list[i].getName();
    d.usb_vendor_id = list[i].getUsbVendorId();
    d.usb_product_id = list[i].getUsbProductId();
    openni::Device device;
    if (device.open(list[i].getUri()) == openni::STATUS_OK) {
      d.serial = ReadSerial(device);
      device.close();
    }
    out.push_back(d);
  }
  return out;
}

std::unique_ptr<Source> OpenDevices(const Rig& rig, const SourceOptions& options) {
  rig.Validate();
  options.Validate();
  auto session = std::make_shared<OpenNISession>();
  const std::vector<DeviceInfo> devices = ListDevices();
  std::vector<bool> taken(devices.size(), false);
  std::vector<SensorBinding> bindings(rig.sensors.size());
  std::vector<bool> bound(rig.sensors.size(), false);
  auto describe = [&] {
    std::ostringstream s;
    if (devices.empty()) s << "no devices";
    for (size_t i = 0; i < devices.size(); ++i) {
      s << (i ? ", " : "") << devices[i].uri;
      if (!devices[i].serial.empty()) s << " (serial " << devices[i].serial << ")";
    }
    return s.str();
  };
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const std::string& wanted = rig.sensors[s].device;
    if (wanted.empty()) continue;
    for (size_t d = 0; d < devices.size() && !bound[s]; ++d) {
      if (taken[d]) continue;
      const bool by_serial = !devices[d].serial.empty() && devices[d].serial == wanted;
      if (by_serial || devices[d].uri == wanted) {
        taken[d] = bound[s] = true;
        bindings[s] = {rig.sensors[s].name, devices[d].uri, devices[d].serial, by_serial ? "serial" : "uri"};
      }
    }
    VOXMOCAP_CHECK(bound[s], "rig sensor '" << rig.sensors[s].name << "' names device '" << wanted
                                            << "', which no device has as serial or URI (OpenNI2 sees "
                                            << describe() << ")");
  }
  size_t next = 0;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    if (bound[s]) continue;
    while (next < devices.size() && taken[next]) ++next;
    VOXMOCAP_CHECK(next < devices.size(), "the rig has " << rig.sensors.size() << " sensors but OpenNI2 sees only "
                                                         << devices.size() << " devices: " << describe());
    taken[next] = bound[s] = true;
    bindings[s] = {rig.sensors[s].name, devices[next].uri, devices[next].serial, "enumeration order"};
  }
  std::vector<std::unique_ptr<SensorReader>> readers;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    std::cerr << "capture: sensor '" << bindings[s].sensor << "' <- " << bindings[s].uri;
    if (!bindings[s].serial.empty()) std::cerr << " (serial " << bindings[s].serial << ")";
    std::cerr << " by " << bindings[s].how << "\n";
    readers.push_back(std::make_unique<OpenNIReader>(session, static_cast<int>(s), rig.sensors[s], bindings[s],
                                                     /*is_file=*/false, options));
  }
  return std::make_unique<Source>(rig, std::move(readers), options, "devices");
}

std::unique_ptr<Source> OpenOniFiles(const Rig& rig, const std::vector<std::string>& paths,
                                     const SourceOptions& options,
                                     const std::vector<int64_t>& first_timestamps_us) {
  rig.Validate();
  options.Validate();
  VOXMOCAP_CHECK(paths.size() == rig.sensors.size(),
                 "OpenOniFiles: " << paths.size() << " files for " << rig.sensors.size() << " rig sensors");
  VOXMOCAP_CHECK(first_timestamps_us.empty() || first_timestamps_us.size() == paths.size(),
                 "OpenOniFiles: " << first_timestamps_us.size() << " first timestamps for " << paths.size() << " files");
  std::vector<int> frames;
  for (const std::string& path : paths) {
    frames.push_back(static_cast<int>(std::min<int64_t>(CheckOniFile(path).max_stream_frames, INT32_MAX)));
  }
  auto session = std::make_shared<OpenNISession>();
  std::vector<std::unique_ptr<SensorReader>> readers;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    SensorBinding b{rig.sensors[s].name, paths[s], "", "recording"};
    readers.push_back(
        std::make_unique<OpenNIReader>(session, static_cast<int>(s), rig.sensors[s], b, /*is_file=*/true, options,
                                       s < first_timestamps_us.size() ? first_timestamps_us[s] : 0, frames[s]));
  }
  return std::make_unique<Source>(rig, std::move(readers), options, "oni files");
}

}  // namespace voxmocap::capture
