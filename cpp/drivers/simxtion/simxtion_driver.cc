// An OpenNI2 driver of simulated Xtions: one virtual device a sensor of a dataset folder,
// whose depth stream plays that sensor's frames with their timestamps. OpenNI2 loads it
// like a vendor driver (any file lib*.so in its driver folder), so every OpenNI2 program
// sees the devices; the configuration (simxtion_config.h) says what they play and which
// faults they show.
//
// The dataset's sensors are the hardware (SimSensor): they outlive the device handles
// OpenNI2 opens on them, so a device unplugged and plugged in again goes on where it was.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

// ONI_EXPORT_DRIVER allocates the driver with OpenNI2's internal XnLib macros, which the
// public headers do not ship.
#define XN_NEW(type, arg) new type(arg)
#define XN_DELETE(p) delete (p)
#include <Driver/OniDriverAPI.h>

#include "simxtion_config.h"
#include "voxmocap/io/dataset_folder.h"
#include "voxmocap/io/png_io.h"

namespace voxmocap::simxtion {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kMaxDepthMm = 10000;

void CopyString(char* dest, const std::string& src, size_t size) {
  std::strncpy(dest, src.c_str(), size - 1);
  dest[size - 1] = '\0';
}

struct SimSensor {
  int index = 0;
  std::string name;
  OniDeviceInfo info{};
  int width = 0, height = 0, fps = 30;
  float horizontal_fov = 0, vertical_fov = 0;
  std::vector<int64_t> timestamps_us;
  std::vector<std::string> paths;
  SensorFaults faults;

  // Guarded by SimDriver::mutex_.
  bool connected = true;
  int cursor = 0;
  bool stall_done = false;
  Pacing pacing = Pacing::kRealtime;
  double speed = 1.0;
  bool loop = false;
  int loops = 0;  // passes completed (loop: true)
};

class SimDriver;

class SimDepthStream : public oni::driver::StreamBase {
 public:
  SimDepthStream(SimDriver* driver, SimSensor* sensor) : driver_(driver), sensor_(sensor) {}
  ~SimDepthStream() override { stop(); }

  OniStatus start() override;
  void stop() override;

  void Trigger() {
    std::lock_guard<std::mutex> lock(mutex_);
    triggered_ = true;
    wake_.notify_all();
  }

  OniStatus getProperty(int id, void* data, int* size) override;
  OniStatus setProperty(int id, const void* data, int size) override;
  OniBool isPropertySupported(int id) override;

 private:
  void Run();
  // False when the stream was stopped meanwhile.
  bool WaitUntil(Clock::time_point t);
  bool WaitForTrigger();
  void Send(int frame);
  OniVideoMode Mode() const;

  SimDriver* driver_;
  SimSensor* sensor_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool running_ = false;
  bool triggered_ = false;
  std::atomic<bool> mirroring_{true};  // an Xtion's default under OpenNI2
  std::thread thread_;
  // Frames already decoded, for the next loop over the dataset, up to kDecodedBytes (Send,
  // on the stream's thread, alone reads and writes them). A real sensor hands its frames
  // over without inflating files; three PNG streams at 30 Hz cost about a tenth of a 2-core
  // machine, taken from the capture it is there to exercise.
  static constexpr size_t kDecodedBytes = size_t{192} << 20;
  std::vector<std::shared_ptr<const Image<uint16_t>>> decoded_;
  size_t decoded_bytes_ = 0;
};

class SimDevice : public oni::driver::DeviceBase {
 public:
  SimDevice(SimDriver* driver, SimSensor* sensor) : driver_(driver), sensor_(sensor) {
    mode_.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
    mode_.resolutionX = sensor->width;
    mode_.resolutionY = sensor->height;
    mode_.fps = sensor->fps;
    info_.sensorType = ONI_SENSOR_DEPTH;
    info_.numSupportedVideoModes = 1;
    info_.pSupportedVideoModes = &mode_;
  }

  OniStatus getSensorInfoList(OniSensorInfo** infos, int* count) override {
    *infos = &info_;
    *count = 1;
    return ONI_STATUS_OK;
  }

  oni::driver::StreamBase* createStream(OniSensorType type) override {
    if (type != ONI_SENSOR_DEPTH) return nullptr;
    std::lock_guard<std::mutex> lock(mutex_);
    streams_.push_back(new SimDepthStream(driver_, sensor_));
    return streams_.back();
  }

  void destroyStream(oni::driver::StreamBase* stream) override {
    std::lock_guard<std::mutex> lock(mutex_);
    streams_.erase(std::remove(streams_.begin(), streams_.end(), stream), streams_.end());
    delete stream;
  }

  OniStatus tryManualTrigger() override {
    std::lock_guard<std::mutex> lock(mutex_);
    for (SimDepthStream* s : streams_) s->Trigger();
    return ONI_STATUS_OK;
  }

  OniStatus getProperty(int id, void* data, int* size) override;
  OniStatus setProperty(int id, const void* data, int size) override;
  OniBool isPropertySupported(int id) override {
    return id == ONI_DEVICE_PROPERTY_SERIAL_NUMBER || id == ONI_DEVICE_PROPERTY_DRIVER_VERSION ||
           id == ONI_DEVICE_PROPERTY_PLAYBACK_SPEED || id == ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION;
  }

 private:
  SimDriver* driver_;
  SimSensor* sensor_;
  OniVideoMode mode_{};
  OniSensorInfo info_{};
  std::mutex mutex_;
  std::vector<SimDepthStream*> streams_;
};

class SimDriver : public oni::driver::DriverBase {
 public:
  explicit SimDriver(OniDriverServices* services) : DriverBase(services) {}
  ~SimDriver() override { shutdown(); }

  OniStatus initialize(oni::driver::DeviceConnectedCallback connected,
                       oni::driver::DeviceDisconnectedCallback disconnected,
                       oni::driver::DeviceStateChangedCallback state_changed, void* cookie) override {
    DriverBase::initialize(connected, disconnected, state_changed, cookie);
    const char* path = std::getenv(kConfigEnvironmentVariable);
    if (path == nullptr || *path == '\0') return ONI_STATUS_OK;
    try {
      Load(path);
    } catch (const std::exception& e) {
      // A broken configuration must be seen by whoever runs the program, not only by
      // callers of OpenNI2's extended error.
      std::fprintf(stderr, "voxmocap simulated Xtion driver: %s\n", e.what());
      getServices().errorLoggerAppend("voxmocap simulated Xtion driver: %s", e.what());
      sensors_.clear();
      return ONI_STATUS_OK;
    }
    for (auto& s : sensors_) deviceConnected(&s->info);
    return ONI_STATUS_OK;
  }

  oni::driver::DeviceBase* deviceOpen(const char* uri, const char* /*mode*/) override {
    SimSensor* sensor = Find(uri);
    if (sensor == nullptr) return nullptr;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!sensor->connected) {
        getServices().errorLoggerAppend("simulated Xtion '%s' is unplugged", uri);
        return nullptr;
      }
    }
    return new SimDevice(this, sensor);
  }

  void deviceClose(oni::driver::DeviceBase* device) override { delete device; }

  OniStatus tryDevice(const char* uri) override {
    SimSensor* sensor = Find(uri);
    if (sensor == nullptr) return ONI_STATUS_ERROR;
    std::lock_guard<std::mutex> lock(mutex_);
    return sensor->connected ? ONI_STATUS_OK : ONI_STATUS_ERROR;
  }

  void shutdown() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
      wake_.notify_all();
    }
    for (auto& t : timers_) {
      if (t.joinable()) t.join();
    }
    timers_.clear();
  }

  // The wall time frame `frame` of `sensor` is due at, in realtime pacing: every sensor
  // plays the scene on one clock, started by the first stream started.
  Clock::time_point DueTime(const SimSensor& sensor, int frame) {
    std::lock_guard<std::mutex> lock(mutex_);
    return DueTimeLocked(sensor, frame);
  }
  Clock::time_point DueTimeLocked(const SimSensor& sensor, int frame) {
    if (!epoch_set_) {
      epoch_ = Clock::now();
      epoch_set_ = true;
    }
    const double offset_us = static_cast<double>(Timestamp(sensor, frame) - first_timestamp_us_) / sensor.speed;
    return epoch_ + std::chrono::microseconds(static_cast<int64_t>(offset_us));
  }
  // Frame `frame`'s timestamp; each pass of a looping sensor comes one span later, so that
  // time never runs backwards.
  int64_t Timestamp(const SimSensor& sensor, int frame) const {
    return sensor.timestamps_us[frame] + sensor.loops * loop_span_us_;
  }

  // Called by a stream about to send frame `frame`: applies the unplug fault.
  // Returns false when the device is (now) unplugged.
  bool StillConnected(SimSensor* sensor, int frame) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!sensor->connected) return false;
    if (sensor->faults.disconnect_after_frames < 0 || frame != sensor->faults.disconnect_after_frames) {
      return true;
    }
    sensor->connected = false;
    sensor->faults.disconnect_after_frames = -1;  // once
    const int reconnect_ms = sensor->faults.reconnect_after_ms;
    lock.unlock();
    deviceDisconnected(&sensor->info);
    if (reconnect_ms >= 0) {
      lock.lock();
      timers_.emplace_back([this, sensor, reconnect_ms] {
        std::unique_lock<std::mutex> l(mutex_);
        if (wake_.wait_for(l, std::chrono::milliseconds(reconnect_ms), [this] { return stopping_; })) return;
        sensor->connected = true;
        l.unlock();
        deviceConnected(&sensor->info);
      });
    }
    return false;
  }

  std::mutex& mutex() { return mutex_; }

 private:
  SimSensor* Find(const char* uri) {
    for (auto& s : sensors_) {
      if (std::strcmp(s->info.uri, uri) == 0) return s.get();
    }
    return nullptr;
  }

  void Load(const std::string& config_path) {
    const Config config = Config::Load(config_path);
    const DatasetFolder dataset = DatasetFolder::Open(config.dataset);
    const DatasetSequenceEntry& sequence = dataset.Sequence(config.sequence);
    const auto stamps = dataset.SensorTimestampsUs(sequence.name);
    std::vector<int> chosen;
    if (config.sensors.empty()) {
      for (size_t i = 0; i < dataset.sensors.size(); ++i) chosen.push_back(static_cast<int>(i));
    } else {
      for (const auto& name : config.sensors) chosen.push_back(dataset.rig.IndexOf(name));
    }
    for (const auto& [name, faults] : config.faults) {
      (void)faults;
      dataset.rig.IndexOf(name);  // throws naming the unknown sensor
    }
    first_timestamp_us_ = INT64_MAX;
    for (int i : chosen) {
      auto s = std::make_unique<SimSensor>();
      const Sensor& rig_sensor = dataset.rig.sensors[i];
      s->index = i;
      s->name = rig_sensor.name;
      s->width = rig_sensor.intrinsics.width;
      s->height = rig_sensor.intrinsics.height;
      s->fps = std::max(1, static_cast<int>(std::lround(dataset.frame_rate_hz)));
      s->horizontal_fov = static_cast<float>(2 * std::atan(0.5 * s->width / rig_sensor.intrinsics.fx));
      s->vertical_fov = static_cast<float>(2 * std::atan(0.5 * s->height / rig_sensor.intrinsics.fy));
      s->pacing = config.pacing;
      s->speed = config.speed;
      s->loop = config.loop;
      auto it = config.faults.find(s->name);
      if (it != config.faults.end()) s->faults = it->second;
      s->timestamps_us = stamps[i];
      if (s->faults.timestamp_jitter_us > 0) {
        std::mt19937_64 rng(s->faults.seed * 1000003u + static_cast<uint64_t>(i));
        std::uniform_int_distribution<int64_t> noise(-s->faults.timestamp_jitter_us, s->faults.timestamp_jitter_us);
        for (auto& t : s->timestamps_us) t += noise(rng);
      }
      for (int f : s->faults.repeat_timestamp_frames) {
        if (f >= 1 && f < static_cast<int>(s->timestamps_us.size())) s->timestamps_us[f] = s->timestamps_us[f - 1];
      }
      for (int f = 0; f < sequence.num_frames; ++f) s->paths.push_back(dataset.DepthPath(sequence.name, i, f));
      if (!s->timestamps_us.empty()) {
        first_timestamp_us_ = std::min(first_timestamp_us_, *std::min_element(s->timestamps_us.begin(), s->timestamps_us.end()));
      }
      CopyString(s->info.uri, kUriPrefix + s->name, sizeof(s->info.uri));
      CopyString(s->info.vendor, "voxmocap", sizeof(s->info.vendor));
      CopyString(s->info.name, "Simulated Xtion", sizeof(s->info.name));
      sensors_.push_back(std::move(s));
    }
    if (first_timestamp_us_ == INT64_MAX) first_timestamp_us_ = 0;
    int64_t last = first_timestamp_us_;
    for (const auto& s : sensors_) {
      for (int64_t t : s->timestamps_us) last = std::max(last, t);
    }
    loop_span_us_ = last - first_timestamp_us_ + static_cast<int64_t>(std::llround(1e6 / dataset.frame_rate_hz));
  }

  std::vector<std::unique_ptr<SimSensor>> sensors_;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  std::vector<std::thread> timers_;
  bool epoch_set_ = false;
  Clock::time_point epoch_;
  int64_t first_timestamp_us_ = 0;
  int64_t loop_span_us_ = 0;  // first to last timestamp of all sensors, plus a frame period

 public:
  friend class SimDepthStream;
};

OniVideoMode SimDepthStream::Mode() const {
  OniVideoMode mode{};
  mode.pixelFormat = ONI_PIXEL_FORMAT_DEPTH_1_MM;
  mode.resolutionX = sensor_->width;
  mode.resolutionY = sensor_->height;
  mode.fps = sensor_->fps;
  return mode;
}

OniStatus SimDepthStream::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_) return ONI_STATUS_OK;
  running_ = true;
  thread_ = std::thread(&SimDepthStream::Run, this);
  return ONI_STATUS_OK;
}

void SimDepthStream::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    running_ = false;
    wake_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
}

bool SimDepthStream::WaitUntil(Clock::time_point t) {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_until(lock, t, [this] { return !running_; });
  return running_;
}

bool SimDepthStream::WaitForTrigger() {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait(lock, [this] { return !running_ || triggered_; });
  triggered_ = false;
  return running_;
}

void SimDepthStream::Run() {
  const int num_frames = static_cast<int>(sensor_->paths.size());
  bool first = true;
  while (true) {
    int frame;
    Pacing pacing;
    {
      std::lock_guard<std::mutex> lock(driver_->mutex());
      if (!sensor_->connected) return;  // unplugged: this handle's streams are dead
      pacing = sensor_->pacing;
      if (first && pacing == Pacing::kRealtime && driver_->epoch_set_ && (sensor_->cursor > 0 || sensor_->loops > 0)) {
        // Plugged in again while the scene went on: join it where it is now, however many
        // passes of a looping scene went by meanwhile.
        const auto now = Clock::now();
        while (num_frames > 0 && driver_->DueTimeLocked(*sensor_, sensor_->cursor) < now) {
          if (++sensor_->cursor < num_frames) continue;
          if (!sensor_->loop) break;
          ++sensor_->loops;
          sensor_->cursor = 0;
        }
      }
      frame = sensor_->cursor;
    }
    first = false;
    if (frame >= num_frames) {
      if (!sensor_->loop || num_frames == 0) {
        WaitUntil(Clock::time_point::max());
        return;
      }
      std::lock_guard<std::mutex> lock(driver_->mutex());
      ++sensor_->loops;
      sensor_->cursor = 0;
      sensor_->stall_done = false;
      continue;
    }
    if (pacing == Pacing::kManual) {
      if (!WaitForTrigger()) return;
    } else if (pacing == Pacing::kRealtime) {
      if (!WaitUntil(driver_->DueTime(*sensor_, frame))) return;
    }
    if (!driver_->StillConnected(sensor_, frame)) return;
    bool stall = false;
    {
      std::lock_guard<std::mutex> lock(driver_->mutex());
      if (frame == sensor_->faults.stall_at_frame && !sensor_->stall_done) {
        sensor_->stall_done = true;
        stall = true;
      }
    }
    if (stall) {
      if (!WaitUntil(Clock::now() + std::chrono::milliseconds(sensor_->faults.stall_ms))) return;
      if (pacing == Pacing::kRealtime) {
        // The frames due while the sensor hung are lost, as with a real one.
        const auto now = Clock::now();
        int next = frame;
        while (next < num_frames && driver_->DueTime(*sensor_, next) < now) ++next;
        if (next > frame) {
          std::lock_guard<std::mutex> lock(driver_->mutex());
          sensor_->cursor = next;
          continue;
        }
      }
    }
    // A trigger that comes while this frame is being made asks for the next one, as with
    // OpenNI2's file player (it clears its trigger when it takes it, not when it has sent).
    Send(frame);
    std::lock_guard<std::mutex> lock(driver_->mutex());
    if (sensor_->cursor == frame) sensor_->cursor = frame + 1;
  }
}

void SimDepthStream::Send(int frame) {
  const int w = sensor_->width, h = sensor_->height;
  if (decoded_.size() != sensor_->paths.size()) decoded_.assign(sensor_->paths.size(), nullptr);
  std::shared_ptr<const Image<uint16_t>> decoded = decoded_[frame];
  if (!decoded) {
    try {
      auto read = std::make_shared<Image<uint16_t>>(ReadPng16(sensor_->paths[frame]));
      if (read->width != w || read->height != h) {
        throw std::invalid_argument(sensor_->paths[frame] + ": image size differs from the rig's");
      }
      decoded = std::move(read);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "voxmocap simulated Xtion driver: %s\n", e.what());
      return;
    }
    const size_t bytes = sizeof(uint16_t) * static_cast<size_t>(w) * h;
    if (decoded_bytes_ + bytes <= kDecodedBytes) {
      decoded_[frame] = decoded;
      decoded_bytes_ += bytes;
    }
  }
  const Image<uint16_t>& image = *decoded;
  OniFrame* out = getServices().acquireFrame();
  if (out == nullptr) return;
  uint16_t* pixels = static_cast<uint16_t*>(out->data);
  const bool corrupt = sensor_->faults.corrupt_frames.count(frame) > 0;
  if (corrupt) {
    // A torn transfer: half the payload arrives, and what arrives is noise.
    std::mt19937 rng(static_cast<uint32_t>(frame * 7919 + sensor_->index));
    for (int i = 0; i < w * h; ++i) pixels[i] = static_cast<uint16_t>(rng());
    out->dataSize = w * h;
  } else if (mirroring_) {
    for (int r = 0; r < h; ++r) {
      const uint16_t* src = image.pixels.data() + static_cast<size_t>(r) * w;
      uint16_t* dst = pixels + static_cast<size_t>(r) * w;
      for (int c = 0; c < w; ++c) dst[c] = src[w - 1 - c];
    }
  } else {
    std::memcpy(pixels, image.pixels.data(), sizeof(uint16_t) * w * h);
  }
  out->frameIndex = frame + 1;  // OpenNI2 counts frames from 1
  out->videoMode = Mode();
  out->width = w;
  out->height = h;
  out->cropOriginX = out->cropOriginY = 0;
  out->croppingEnabled = FALSE;
  out->sensorType = ONI_SENSOR_DEPTH;
  out->stride = w * static_cast<int>(sizeof(uint16_t));
  int64_t stamp;
  {
    std::lock_guard<std::mutex> lock(driver_->mutex());
    stamp = driver_->Timestamp(*sensor_, frame);
  }
  out->timestamp = static_cast<uint64_t>(std::max<int64_t>(0, stamp));
  raiseNewFrame(out);
  getServices().releaseFrame(out);
}

template <typename T>
OniStatus Put(void* data, int* size, T value) {
  if (*size != static_cast<int>(sizeof(T))) return ONI_STATUS_BAD_PARAMETER;
  std::memcpy(data, &value, sizeof(T));
  return ONI_STATUS_OK;
}

OniStatus SimDepthStream::getProperty(int id, void* data, int* size) {
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
      return Put(data, size, Mode());
    case ONI_STREAM_PROPERTY_MIRRORING:
      return Put<OniBool>(data, size, mirroring_ ? TRUE : FALSE);
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
      return Put(data, size, sensor_->horizontal_fov);
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
      return Put(data, size, sensor_->vertical_fov);
    case ONI_STREAM_PROPERTY_MAX_VALUE:
      return Put(data, size, kMaxDepthMm);
    case ONI_STREAM_PROPERTY_MIN_VALUE:
      return Put(data, size, 0);
    case ONI_STREAM_PROPERTY_STRIDE:
      return Put(data, size, sensor_->width * static_cast<int>(sizeof(uint16_t)));
    case ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES:
      if (sensor_->loop) return ONI_STATUS_NOT_SUPPORTED;
      return Put(data, size, static_cast<int>(sensor_->paths.size()));
    case ONI_STREAM_PROPERTY_CROPPING: {
      OniCropping none{};
      return Put(data, size, none);
    }
    default:
      return ONI_STATUS_NOT_SUPPORTED;
  }
}

OniStatus SimDepthStream::setProperty(int id, const void* data, int size) {
  if (id == ONI_STREAM_PROPERTY_MIRRORING) {
    if (size != static_cast<int>(sizeof(OniBool))) return ONI_STATUS_BAD_PARAMETER;
    mirroring_ = *static_cast<const OniBool*>(data) != FALSE;
    return ONI_STATUS_OK;
  }
  if (id == ONI_STREAM_PROPERTY_VIDEO_MODE) {
    if (size != static_cast<int>(sizeof(OniVideoMode))) return ONI_STATUS_BAD_PARAMETER;
    const OniVideoMode& m = *static_cast<const OniVideoMode*>(data);
    const OniVideoMode ours = Mode();
    if (m.pixelFormat == ours.pixelFormat && m.resolutionX == ours.resolutionX &&
        m.resolutionY == ours.resolutionY && m.fps == ours.fps) {
      return ONI_STATUS_OK;
    }
    return ONI_STATUS_NOT_SUPPORTED;
  }
  return ONI_STATUS_NOT_SUPPORTED;
}

OniBool SimDepthStream::isPropertySupported(int id) {
  switch (id) {
    case ONI_STREAM_PROPERTY_VIDEO_MODE:
    case ONI_STREAM_PROPERTY_MIRRORING:
    case ONI_STREAM_PROPERTY_HORIZONTAL_FOV:
    case ONI_STREAM_PROPERTY_VERTICAL_FOV:
    case ONI_STREAM_PROPERTY_MAX_VALUE:
    case ONI_STREAM_PROPERTY_MIN_VALUE:
    case ONI_STREAM_PROPERTY_STRIDE:
    case ONI_STREAM_PROPERTY_CROPPING:
      return TRUE;
    case ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES:
      return sensor_->loop ? FALSE : TRUE;
    default:
      return FALSE;
  }
}

OniStatus SimDevice::getProperty(int id, void* data, int* size) {
  switch (id) {
    case ONI_DEVICE_PROPERTY_SERIAL_NUMBER: {
      if (*size <= static_cast<int>(sensor_->name.size())) return ONI_STATUS_BAD_PARAMETER;
      std::memcpy(data, sensor_->name.c_str(), sensor_->name.size() + 1);
      *size = static_cast<int>(sensor_->name.size() + 1);
      return ONI_STATUS_OK;
    }
    case ONI_DEVICE_PROPERTY_DRIVER_VERSION: {
      OniVersion v{0, 1, 0, 0};
      return Put(data, size, v);
    }
    case ONI_DEVICE_PROPERTY_IMAGE_REGISTRATION:
      return Put(data, size, ONI_IMAGE_REGISTRATION_OFF);
    case ONI_DEVICE_PROPERTY_PLAYBACK_SPEED: {
      std::lock_guard<std::mutex> lock(driver_->mutex());
      const float speed = sensor_->pacing == Pacing::kManual    ? -1.0f
                          : sensor_->pacing == Pacing::kFastest ? 0.0f
                                                                : static_cast<float>(sensor_->speed);
      return Put(data, size, speed);
    }
    default:
      return ONI_STATUS_NOT_SUPPORTED;
  }
}

// The playback speed property, as OpenNI2's file player reads it: -1 is one frame per
// manual trigger, 0 as fast as possible, > 0 the timestamps' pace times that factor.
OniStatus SimDevice::setProperty(int id, const void* data, int size) {
  if (id != ONI_DEVICE_PROPERTY_PLAYBACK_SPEED) return ONI_STATUS_NOT_SUPPORTED;
  if (size != static_cast<int>(sizeof(float))) return ONI_STATUS_BAD_PARAMETER;
  const float speed = *static_cast<const float*>(data);
  std::lock_guard<std::mutex> lock(driver_->mutex());
  if (speed < 0) {
    sensor_->pacing = Pacing::kManual;
  } else if (speed == 0) {
    sensor_->pacing = Pacing::kFastest;
  } else {
    sensor_->pacing = Pacing::kRealtime;
    sensor_->speed = speed;
  }
  return ONI_STATUS_OK;
}

}  // namespace
}  // namespace voxmocap::simxtion

ONI_EXPORT_DRIVER(voxmocap::simxtion::SimDriver)
