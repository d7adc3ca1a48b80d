#include "voxmocap/capture/source.h"

#include <cmath>
#include <deque>
#include <functional>
#include <ctime>
#include <iostream>

#include "voxmocap/core/check.h"

namespace voxmocap::capture {

namespace {

int64_t MonotonicNs() {
  timespec t{};
  clock_gettime(CLOCK_MONOTONIC, &t);
  return static_cast<int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

double ThreadCpuSeconds(clockid_t clock) {
  timespec t{};
  if (clock_gettime(clock, &t) != 0) return 0;
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

double SelfCpuSeconds() { return ThreadCpuSeconds(CLOCK_THREAD_CPUTIME_ID); }

// Reader threads are never ended: Debian's OpenNI2 keeps every thread that ever waited on a
// stream and later probes it with pthread_kill, which crashes once that thread has exited.
// So readers run on threads of this process-wide pool, which an idle reader's thread
// returns to. The pool is never destroyed (its threads wait for work until the process ends).
class ReaderPool {
 public:
  static ReaderPool& Get() {
    static ReaderPool* pool = new ReaderPool;
    return *pool;
  }

  void Run(std::function<void()> job) {
    std::lock_guard<std::mutex> lock(mutex_);
    jobs_.push_back(std::move(job));
    if (idle_ == 0) {
      std::thread([this] { Work(); }).detach();
    } else {
      --idle_;
    }
    wake_.notify_one();
  }

 private:
  void Work() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (true) {
      wake_.wait(lock, [this] { return !jobs_.empty(); });
      auto job = std::move(jobs_.front());
      jobs_.pop_front();
      lock.unlock();
      job();
      lock.lock();
      ++idle_;
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<std::function<void()>> jobs_;
  int idle_ = 0;
};

}  // namespace

struct Source::ReaderTask {
  std::mutex mutex;
  std::condition_variable finished_cv;
  bool finished = false;
  void Wait() {
    std::unique_lock<std::mutex> lock(mutex);
    finished_cv.wait(lock, [this] { return finished; });
  }
};

void SourceOptions::Validate() const {
  sync.Validate();
  VOXMOCAP_CHECK(queue_capacity >= 1, "SourceOptions.queue_capacity: must be >= 1, got " << queue_capacity);
  VOXMOCAP_CHECK(lost_timeout_ms >= 1, "SourceOptions.lost_timeout_ms: must be >= 1, got " << lost_timeout_ms);
  VOXMOCAP_CHECK(reconnect_interval_ms >= 1,
                 "SourceOptions.reconnect_interval_ms: must be >= 1, got " << reconnect_interval_ms);
  VOXMOCAP_CHECK(std::isnan(playback_speed) || playback_speed == -1.0 || playback_speed >= 0,
                 "SourceOptions.playback_speed: -1 (as fast as read), 0 (fastest) or > 0, got " << playback_speed);
}

Source::Source(Rig rig, std::vector<std::unique_ptr<SensorReader>> readers, const SourceOptions& options,
               std::string description)
    : rig_(std::move(rig)),
      options_(options),
      description_(std::move(description)),
      readers_(std::move(readers)),
      sync_(static_cast<int>(rig_.sensors.size()), options.sync) {
  options_.Validate();
  VOXMOCAP_CHECK(readers_.size() == rig_.sensors.size(),
                 "Source: " << readers_.size() << " readers for " << rig_.sensors.size() << " sensors");
  start_ns_ = MonotonicNs();
  const size_t n = readers_.size();
  last_timestamp_us_.assign(n, -1);
  blocking_.assign(n, !options_.drop_oldest);
  for (size_t i = 0; i < n; ++i) sync_.SetPatient(static_cast<int>(i), !options_.drop_oldest);
  thread_clocks_.assign(n, CLOCK_THREAD_CPUTIME_ID);
  clock_ready_.assign(n, false);
  reader_cpu_s_.assign(n, -1.0);
  reader_cpu_start_s_.assign(n, 0.0);
  if (!options_.paused) Start();
}

bool Source::started() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return started_;
}

void Source::Start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (started_ || closed_) return;
  started_ = true;
  const size_t n = readers_.size();
  for (size_t i = 0; i < n; ++i) {
    auto task = std::make_shared<ReaderTask>();
    tasks_.push_back(task);
    ReaderPool::Get().Run([this, i, task] {
      clockid_t clock;
      const double cpu_start = SelfCpuSeconds();
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (pthread_getcpuclockid(pthread_self(), &clock) == 0) {
          thread_clocks_[i] = clock;
          clock_ready_[i] = true;
          reader_cpu_start_s_[i] = cpu_start;
        }
      }
      try {
        readers_[i]->Run(*this);
      } catch (const std::exception& e) {
        // A reader's failure is its sensor's, never the process's.
        ReportError(static_cast<int>(i), e.what());
        MarkFinished(static_cast<int>(i), std::string("reader failed: ") + e.what());
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        reader_cpu_s_[i] = SelfCpuSeconds() - cpu_start;
      }
      std::lock_guard<std::mutex> lock(task->mutex);
      task->finished = true;
      task->finished_cv.notify_all();
    });
  }
}

Source::~Source() { Close(); }

void Source::Close() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    closed_ = true;
    stopping_ = true;
    frames_changed_.notify_all();
    room_.notify_all();
  }
  for (auto& r : readers_) r->Interrupt();
  for (auto& t : tasks_) t->Wait();
  // The readers go now, not with the source: their devices, streams and files close here.
  closed_bindings_ = bindings();
  readers_.clear();
}

int64_t Source::NowUs() const { return (MonotonicNs() - start_ns_) / 1000; }

bool Source::Deliver(CapturedFrame frame) {
  const int s = frame.sensor;
  std::unique_lock<std::mutex> lock(mutex_);
  if (blocking_[s]) {
    room_.wait(lock, [&] { return stopping_.load() || sync_.queued(s) < options_.queue_capacity; });
    if (stopping_) return false;
  } else {
    while (sync_.queued(s) >= options_.queue_capacity) sync_.DropOldest(s);
  }
  if (sync_.state(s) == SensorState::kLost) {
    sync_.SetState(s, SensorState::kLive);
    AddEvent(s, SensorEvent::Kind::kRecovered, "frames again");
  }
  last_timestamp_us_[s] = frame.timestamp_us;
  sync_.Push(std::move(frame), NowUs());
  frames_changed_.notify_all();
  return !stopping_;
}

void Source::SetBlocking(int sensor, bool blocking) {
  std::lock_guard<std::mutex> lock(mutex_);
  blocking_.at(sensor) = blocking;
  sync_.SetPatient(sensor, blocking);
  frames_changed_.notify_all();
}

void Source::CountGaps(int sensor, int64_t frames) {
  std::lock_guard<std::mutex> lock(mutex_);
  sync_.mutable_counters()[sensor].gaps += frames;
}

void Source::CountCorrupt(int sensor) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto& c = sync_.mutable_counters()[sensor];
  ++c.received;
  ++c.corrupt;
}

void Source::AddEvent(int sensor, SensorEvent::Kind kind, const std::string& detail) {
  SensorEvent e;
  e.sensor = sensor;
  e.kind = kind;
  e.time_us = NowUs();
  e.last_timestamp_us = last_timestamp_us_[sensor];
  e.detail = detail;
  events_.push_back(e);
  std::cerr << "capture: sensor '" << rig_.sensors[sensor].name << "' " << EventKindName(kind) << " at "
            << e.time_us / 1000 << " ms";
  if (e.last_timestamp_us >= 0) std::cerr << " (last frame " << e.last_timestamp_us << " us)";
  std::cerr << ": " << detail << "\n";
}

void Source::MarkLost(int sensor, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (sync_.state(sensor) != SensorState::kLive) return;
  sync_.SetState(sensor, SensorState::kLost);
  ++sync_.mutable_counters()[sensor].losses;
  AddEvent(sensor, SensorEvent::Kind::kLost, why);
  frames_changed_.notify_all();
}

void Source::MarkLive(int sensor, SensorEvent::Kind kind, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (kind == SensorEvent::Kind::kReconnected) ++sync_.mutable_counters()[sensor].reconnects;
  if (sync_.state(sensor) == SensorState::kLost) sync_.SetState(sensor, SensorState::kLive);
  AddEvent(sensor, kind, why);
  frames_changed_.notify_all();
}

void Source::MarkFinished(int sensor, const std::string& why) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (sync_.state(sensor) == SensorState::kFinished) return;
  sync_.SetState(sensor, SensorState::kFinished);
  AddEvent(sensor, SensorEvent::Kind::kFinished, why);
  frames_changed_.notify_all();
}

void Source::ReportError(int sensor, const std::string& what) {
  std::lock_guard<std::mutex> lock(mutex_);
  AddEvent(sensor, SensorEvent::Kind::kError, what);
}

bool Source::Sleep(int ms) {
  std::unique_lock<std::mutex> lock(mutex_);
  room_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stopping_.load(); });
  return !stopping_;
}

std::optional<FrameSet> Source::Next(int timeout_ms) {
  Start();
  const double cpu_start = SelfCpuSeconds();
  const int64_t give_up = timeout_ms < 0 ? -1 : NowUs() + static_cast<int64_t>(timeout_ms) * 1000;
  std::unique_lock<std::mutex> lock(mutex_);
  std::optional<FrameSet> set;
  while (!stopping_) {
    set = sync_.Pop(NowUs());
    if (set) {
      room_.notify_all();
      break;
    }
    if (sync_.Exhausted()) break;
    const int64_t now = NowUs();
    if (give_up >= 0 && now >= give_up) break;
    int64_t wake = give_up;
    const int64_t deadline = sync_.Deadline();
    if (deadline >= 0 && (wake < 0 || deadline < wake)) wake = deadline;
    // CPU time is measured only while working, so the wait is left out of it.
    consumer_cpu_s_ += SelfCpuSeconds() - cpu_start;
    if (wake < 0) {
      frames_changed_.wait(lock);
    } else {
      frames_changed_.wait_for(lock, std::chrono::microseconds(std::max<int64_t>(wake - now, 0) + 200));
    }
    consumer_cpu_s_ -= SelfCpuSeconds() - cpu_start;
  }
  consumer_cpu_s_ += SelfCpuSeconds() - cpu_start;
  return set;
}

bool Source::finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sync_.Exhausted();
}

std::vector<SensorBinding> Source::bindings() const {
  if (readers_.empty()) return closed_bindings_;
  std::vector<SensorBinding> out;
  for (const auto& r : readers_) out.push_back(r->binding());
  return out;
}

std::vector<SensorCounters> Source::counters() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return sync_.counters();
}

std::vector<SensorEvent> Source::events() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return events_;
}

std::vector<SensorState> Source::states() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<SensorState> out;
  for (int s = 0; s < sync_.num_sensors(); ++s) out.push_back(sync_.state(s));
  return out;
}

double Source::cpu_seconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  double total = consumer_cpu_s_;
  for (size_t i = 0; i < reader_cpu_s_.size(); ++i) {
    if (reader_cpu_s_[i] >= 0) {
      total += reader_cpu_s_[i];
    } else if (clock_ready_[i]) {
      total += ThreadCpuSeconds(thread_clocks_[i]) - reader_cpu_start_s_[i];
    }
  }
  return total;
}

}  // namespace voxmocap::capture
