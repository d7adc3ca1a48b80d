#include "voxmocap/live/live_capture.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <sstream>
#include <thread>

#include "voxmocap/core/check.h"
#include "voxmocap/live/line_outputs.h"
#include "voxmocap/live/skeleton_line.h"
#include "voxmocap/pipeline/warm_up.h"

namespace voxmocap::live {

namespace {

using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void AddStages(const StageTimings& t, StageMs* sum) {
  sum->segment += t.segment_ms;
  sum->carve += t.carve_ms;
  sum->turn += t.turn_ms;
  sum->classify += t.classify_ms;
  sum->joints += t.joints_ms;
  sum->total += t.total_ms;
}

StageMs MeanStages(const StageMs& sum, int64_t n) {
  if (n <= 0) return {};
  const double k = 1.0 / static_cast<double>(n);
  return {sum.segment * k, sum.carve * k, sum.turn * k, sum.classify * k, sum.joints * k, sum.total * k};
}

struct PendingLine {
  std::string line;
  int64_t last_arrival_us = 0;  // of the set's last frame, on the source's clock
};

}  // namespace

void LiveCaptureOptions::Validate() const {
  VOXMOCAP_CHECK(frame_set_queue >= 1 && frame_set_queue <= 64,
                 "capture.frame_set_queue: must be in 1..64, got " << frame_set_queue);
  VOXMOCAP_CHECK(line_queue >= 1 && line_queue <= 1 << 16, "capture.line_queue: must be in 1..65536, got " << line_queue);
  VOXMOCAP_CHECK(pipeline_workers >= 1 && pipeline_workers <= 16,
                 "capture.pipeline_workers: must be in 1..16, got " << pipeline_workers);
  VOXMOCAP_CHECK(std::isfinite(seconds) && seconds >= 0, "capture.seconds: must be >= 0, got " << seconds);
  VOXMOCAP_CHECK(max_frame_sets >= 0, "capture.max_frame_sets: must be >= 0, got " << max_frame_sets);
  VOXMOCAP_CHECK(status_interval_ms >= 10 && status_interval_ms <= 3600000,
                 "capture.status_interval_ms: must be in 10..3600000, got " << status_interval_ms);
}

void LatencyHistogram::Add(double ms) {
  if (!(ms >= 0)) ms = 0;
  const double bin = ms / kBinMs;
  bins_[bin >= kBins ? kBins : static_cast<int>(bin)] += 1;
  ++count_;
  max_ms_ = std::max(max_ms_, ms);
}

void LatencyHistogram::Clear() {
  bins_.fill(0);
  count_ = 0;
  max_ms_ = 0;
}

double LatencyHistogram::Percentile(double q) const {
  if (count_ == 0) return std::numeric_limits<double>::quiet_NaN();
  const int64_t rank = std::min<int64_t>(count_ - 1, static_cast<int64_t>(std::floor(q * static_cast<double>(count_))));
  int64_t seen = 0;
  for (int b = 0; b <= kBins; ++b) {
    seen += bins_[b];
    if (seen > rank) return b == kBins ? max_ms_ : (b + 0.5) * kBinMs;
  }
  return max_ms_;
}

struct LiveCapture::State {
  capture::Source& source;
  std::shared_ptr<const SkeletonPipeline> pipeline;
  LiveCaptureOptions options;
  std::vector<int> source_index;  // per pipeline sensor, its index in the source
  std::vector<std::string> names;
  std::unique_ptr<JsonlFile> file;
  std::unique_ptr<UdpPeer> udp;

  std::atomic<bool> stopping{false};  // stop now: no more sets are formed, those formed finish

  std::mutex sets_mutex;
  std::condition_variable sets_changed;
  std::deque<capture::FrameSet> sets;
  int64_t sets_formed = 0;          // under sets_mutex, as the governor counts them
  HeadingSearchGovernor heading_search;  // under sets_mutex
  bool source_done = false;
  bool limit_reached = false;
  int pipelines_warm = 0;  // under sets_mutex: pipeline threads through their warm-up
  std::vector<std::vector<uint16_t>> stand_in;  // the warm-up's frame set, drawn once for every thread

  // Which frame set a pipeline thread took (in order), and which may hand its line on next.
  int64_t next_taken = 0;         // under sets_mutex
  std::mutex order_mutex;
  std::condition_variable order_changed;
  int64_t next_handed = 0;        // under order_mutex

  // The people's headings in the latest frame set that settled them, which the next one
  // follows (FollowsEarlier). Frame sets settle in the order they were taken: with two
  // pipeline threads, a set reaching its turn waits until the one before has settled (after
  // that one's turn, HeadingHandOff), so each follows the set before it, as one thread would.
  std::mutex headings_mutex;
  std::condition_variable headings_changed;
  EarlierHeadings last_headings;
  int64_t last_headings_us = -1;
  int64_t headings_settled = 0;   // frame sets taken whose headings are settled

  // The skeletons of the latest frame set handed on, whose legs the next one's follow
  // (joints/leg_continuity.h); only InOrder's hand-ons touch them, one at a time.
  std::vector<SkeletonJoints> last_legs;
  int64_t last_legs_us = -1;

  std::mutex lines_mutex;
  std::condition_variable lines_changed;
  std::deque<PendingLine> lines;
  int pipelines_running = 0;      // under lines_mutex
  bool pipeline_done = false;
  bool writer_done = false;

  // Statistics, under stats_mutex.
  std::mutex stats_mutex;
  int64_t frame_sets = 0, processed = 0, skipped = 0, light_heading = 0, incomplete = 0, lines_written = 0,
          lines_dropped = 0, pipeline_errors = 0;
  StageMs stage_sum_total, stage_sum_interval;
  int64_t processed_interval = 0;
  LatencyHistogram latency_total, latency_interval;
  std::vector<std::string> warnings;      // since the last status
  std::vector<std::string> all_warnings;  // for the summary (the first kMaxWarnings)
  bool file_failed_reported = false, udp_error_reported = false;
  bool outputs_failed = false;

  State(capture::Source& s, std::shared_ptr<const SkeletonPipeline> p, LiveCaptureOptions o)
      : source(s), pipeline(std::move(p)), options(std::move(o)), heading_search(options.heading_search) {}

  static constexpr size_t kMaxWarnings = 100;

  void WarnLocked(const std::string& w) {
    warnings.push_back(w);
    if (all_warnings.size() < kMaxWarnings) all_warnings.push_back(w);
  }
  void Warn(const std::string& w) {
    std::lock_guard<std::mutex> lock(stats_mutex);
    WarnLocked(w);
  }

  // A played source (a recording, a simulated rig) whose other sensors reached their end:
  // what a lost sensor might still send would make no frame set with them, so it is over.
  bool OnlyLostSensorsLeft() const {
    bool finished = false;
    for (capture::SensorState st : source.states()) {
      if (st == capture::SensorState::kLive) return false;
      finished = finished || st == capture::SensorState::kFinished;
    }
    return finished;
  }

  void SourceLoop();
  void PipelineLoop(int omp_threads);
  // Settles the headings of the frame set taken `taken`-th (at timestamp_us), once every set
  // taken before it has: `headings` become the ones the next set follows (null: unchanged).
  void Settle(int64_t taken, int64_t timestamp_us, const EarlierHeadings* headings);
  // Inside InOrder: each person's legs follow the frame set handed on before (FollowsEarlier).
  void FollowLegs(int64_t timestamp_us, std::vector<PersonSkeleton>* skeletons);
  // Runs `hand_on` once every earlier frame set taken has been handed on.
  void InOrder(int64_t taken, const std::function<void()>& hand_on);
  void WriterLoop();
};

LiveCapture::LiveCapture(capture::Source& source, std::shared_ptr<const SkeletonPipeline> pipeline,
                         LiveCaptureOptions options) {
  options.Validate();
  VOXMOCAP_CHECK(pipeline != nullptr, "capture: no pipeline");
  state_ = std::make_unique<State>(source, std::move(pipeline), std::move(options));
  State& s = *state_;
  const Rig& rig = s.pipeline->rig();
  for (const Sensor& sensor : rig.sensors) {
    int found = -1;
    for (size_t i = 0; i < source.rig().sensors.size(); ++i) {
      if (source.rig().sensors[i].name == sensor.name) found = static_cast<int>(i);
    }
    VOXMOCAP_CHECK(found >= 0, "capture: the source (" << source.description() << ") has no sensor '" << sensor.name
                                                      << "' of the rig");
    s.source_index.push_back(found);
    s.names.push_back(sensor.name);
  }
  if (!s.options.out_path.empty()) s.file = std::make_unique<JsonlFile>(s.options.out_path);
  if (!s.options.udp.empty()) s.udp = std::make_unique<UdpPeer>(s.options.udp);
}

LiveCapture::~LiveCapture() = default;

void LiveCapture::State::SourceLoop() {
  Clock::time_point pace_start;
  int64_t pace_first_us = 0;
  bool paced = false;
  while (!stopping.load()) {
    std::optional<capture::FrameSet> set = source.Next(50);
    if (!set) {
      if (source.finished() || OnlyLostSensorsLeft()) break;
      continue;
    }
    if (stopping.load()) break;  // came after the stop: never formed
    if (options.pace_by_timestamps) {
      if (!paced) {
        paced = true;
        pace_start = Clock::now();
        pace_first_us = set->timestamp_us;
      }
      const auto due = pace_start + std::chrono::microseconds(std::max<int64_t>(0, set->timestamp_us - pace_first_us));
      std::unique_lock<std::mutex> lock(sets_mutex);
      sets_changed.wait_until(lock, due, [&] { return stopping.load(); });
      if (stopping.load()) break;
    }
    bool limit = false;
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++frame_sets;
      limit = options.max_frame_sets > 0 && frame_sets >= options.max_frame_sets;
    }
    {
      std::unique_lock<std::mutex> lock(sets_mutex);
      ++sets_formed;
      const size_t capacity = static_cast<size_t>(options.frame_set_queue);
      if (options.process_every_frame_set) {
        // A stop takes this set too: every set formed is processed or, at the sensors' pace,
        // skipped for want of time.
        sets_changed.wait(lock, [&] { return sets.size() < capacity || stopping.load(); });
      } else if (sets.size() >= capacity) {
        sets.pop_front();
        heading_search.Skipped(sets_formed);
        std::lock_guard<std::mutex> stats(stats_mutex);
        ++skipped;
      }
      sets.push_back(std::move(*set));
    }
    sets_changed.notify_all();
    if (limit) {
      std::lock_guard<std::mutex> lock(sets_mutex);
      limit_reached = true;
      break;
    }
  }
  {
    std::lock_guard<std::mutex> lock(sets_mutex);
    source_done = true;
  }
  sets_changed.notify_all();
}

void LiveCapture::State::InOrder(int64_t taken, const std::function<void()>& hand_on) {
  std::unique_lock<std::mutex> lock(order_mutex);
  order_changed.wait(lock, [&] { return next_handed == taken; });
  hand_on();
  ++next_handed;
  lock.unlock();
  order_changed.notify_all();
}

void LiveCapture::State::Settle(int64_t taken, int64_t timestamp_us, const EarlierHeadings* headings) {
  {
    std::unique_lock<std::mutex> lock(headings_mutex);
    headings_changed.wait(lock, [&] { return headings_settled == taken; });
    if (headings != nullptr) {
      last_headings = *headings;
      last_headings_us = timestamp_us;
    }
    headings_settled = taken + 1;
  }
  headings_changed.notify_all();
}

void LiveCapture::State::FollowLegs(int64_t timestamp_us, std::vector<PersonSkeleton>* skeletons) {
  std::vector<SkeletonJoints*> now;
  for (PersonSkeleton& person : *skeletons) now.push_back(&person.joints);
  if (FollowsEarlier(last_legs_us, timestamp_us)) FollowEarlierLegs(last_legs, &now, pipeline->config().leg_continuity);
  last_legs.clear();
  for (const PersonSkeleton& person : *skeletons) last_legs.push_back(person.joints);
  last_legs_us = timestamp_us;
}

void LiveCapture::State::PipelineLoop(int omp_threads) {
  // The regions that take no num_threads of the pipeline's config (mean shift, the heading's
  // axis, each sensor's pieces) follow it too.
  if (omp_threads > 0) omp_set_num_threads(omp_threads);
  if (options.warm_up && !stand_in.empty()) {
    try {
      WarmUp(*pipeline, stand_in);
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> stats(stats_mutex);
      WarnLocked(std::string("warm-up: ") + e.what() + " (capture goes on)");
    }
  }
  {
    std::lock_guard<std::mutex> lock(sets_mutex);
    ++pipelines_warm;
  }
  sets_changed.notify_all();
  const int n = static_cast<int>(names.size());
  for (;;) {
    capture::FrameSet set;
    int64_t taken = 0;
    bool light = false;
    {
      std::unique_lock<std::mutex> lock(sets_mutex);
      // After a stop the source ends within a read's timeout; the sets it formed until then
      // are still processed, so that a stop skips none (at most the queue's and the ones in
      // hand are left to finish).
      sets_changed.wait(lock, [&] { return !sets.empty() || source_done; });
      if (sets.empty()) break;  // the source is done and everything was taken
      set = std::move(sets.front());
      sets.pop_front();
      taken = next_taken++;
      light = heading_search.Light(sets_formed) && pipeline->config().heading_axes_followed > 1;
    }
    sets_changed.notify_all();

    std::vector<DepthView> views(n);
    std::vector<bool> present(n, false);
    SkeletonLineHeader header;
    header.timestamp_us = set.timestamp_us;
    header.frame = set.index;
    int64_t last_arrival = 0;
    for (int s = 0; s < n; ++s) {
      const int i = source_index[s];
      if (i < static_cast<int>(set.present.size()) && set.present[i]) {
        const capture::CapturedFrame& f = set.frames[i];
        views[s] = {f.depth_mm.data(), f.width, f.height};
        present[s] = true;
        last_arrival = std::max(last_arrival, f.arrival_us);
        header.sensors.push_back(names[s]);
      } else {
        header.missing_sensors.push_back(names[s]);
      }
    }
    if (header.sensors.empty()) {
      Settle(taken, set.timestamp_us, nullptr);
      InOrder(taken, [] {});
      continue;
    }
    PipelineResult result;
    std::string error;
    bool settled = false;
    HeadingHandOff hand_off;
    hand_off.followed_axes = light ? 1 : 0;
    hand_off.earlier = [&] {
      std::unique_lock<std::mutex> lock(headings_mutex);
      headings_changed.wait(lock, [&] { return headings_settled == taken; });
      return FollowsEarlier(last_headings_us, set.timestamp_us) ? last_headings : EarlierHeadings{};
    };
    hand_off.settled = [&](const EarlierHeadings& headings) {
      settled = true;
      Settle(taken, set.timestamp_us, &headings);
    };
    try {
      result = pipeline->Process(views, present, hand_off);
    } catch (const std::exception& e) {
      error = e.what();
    }
    // A set that failed before its turn leaves the earlier headings for the next one.
    if (!settled) Settle(taken, set.timestamp_us, nullptr);
    InOrder(taken, [&] {
      if (!error.empty()) {
        {
          std::lock_guard<std::mutex> stats(stats_mutex);
          ++pipeline_errors;
        }
        Warn("frame set " + std::to_string(set.index) + ": " + error);
        return;
      }
      {
        std::lock_guard<std::mutex> stats(stats_mutex);
        ++processed;
        ++processed_interval;
        if (light) ++light_heading;
        if (!header.missing_sensors.empty()) ++incomplete;
        AddStages(result.timings, &stage_sum_total);
        AddStages(result.timings, &stage_sum_interval);
      }
      FollowLegs(set.timestamp_us, &result.skeletons);
      if (options.on_frame_set) options.on_frame_set({set.index, set.timestamp_us, &views, &present, &result});
      PendingLine pending{SkeletonLine(header, result.skeletons), last_arrival};
      {
        std::unique_lock<std::mutex> lock(lines_mutex);
        const size_t capacity = static_cast<size_t>(options.line_queue);
        if (options.process_every_frame_set) {
          lines_changed.wait(lock, [&] { return lines.size() < capacity || writer_done; });
        }
        if (lines.size() >= capacity || writer_done) {
          std::lock_guard<std::mutex> stats(stats_mutex);
          ++lines_dropped;
        } else {
          lines.push_back(std::move(pending));
        }
      }
      lines_changed.notify_all();
    });
  }
  {
    std::lock_guard<std::mutex> lock(lines_mutex);
    pipeline_done = --pipelines_running == 0;
  }
  lines_changed.notify_all();
}

void LiveCapture::State::WriterLoop() {
  for (;;) {
    PendingLine pending;
    {
      std::unique_lock<std::mutex> lock(lines_mutex);
      lines_changed.wait(lock, [&] { return !lines.empty() || pipeline_done; });
      if (lines.empty()) break;
      pending = std::move(lines.front());
      lines.pop_front();
    }
    lines_changed.notify_all();
    bool delivered = false, any_output = false;
    if (file && !file->failed()) {
      any_output = true;
      if (file->Write(pending.line)) {
        delivered = true;
      } else {
        std::lock_guard<std::mutex> stats(stats_mutex);
        if (!file_failed_reported) {
          file_failed_reported = true;
          WarnLocked(file->error() + "; the file is closed at its last whole line" +
                             (udp ? std::string(", the UDP stream goes on") : std::string()));
        }
      }
    }
    if (udp) {
      any_output = true;
      const int64_t refused = udp->refused();
      const bool sent = udp->Send(pending.line);
      delivered = delivered || sent;
      std::lock_guard<std::mutex> stats(stats_mutex);
      const bool trouble = !sent || udp->refused() > refused;
      if (trouble && !udp_error_reported) {
        udp_error_reported = true;
        WarnLocked(udp->error() + "; lines go on being sent");
      } else if (!trouble && udp_error_reported) {
        udp_error_reported = false;
        WarnLocked(udp->address() + ": sending again");
      }
    }
    if (options.on_line) {
      any_output = delivered = true;
      options.on_line(pending.line);
    }
    const double latency_ms = 1e-3 * static_cast<double>(source.NowUs() - pending.last_arrival_us);
    std::lock_guard<std::mutex> stats(stats_mutex);
    if (delivered || !any_output) {
      ++lines_written;
      latency_total.Add(latency_ms);
      latency_interval.Add(latency_ms);
    } else {
      ++lines_dropped;
    }
    // With only the file, nothing is left to write to once it failed.
    if (file && file->failed() && !udp) outputs_failed = true;
  }
  std::lock_guard<std::mutex> lock(lines_mutex);
  writer_done = true;
}

LiveSummary LiveCapture::Run(const std::function<bool()>& stop,
                             const std::function<void(const LiveStatus&)>& on_status) {
  State& s = *state_;
  const int n = static_cast<int>(s.names.size());
  const int workers = s.options.pipeline_workers;
  // Every worker asks for every core (or the pipeline's num_threads): split between them, a
  // set that runs alone would leave a core idle. The OpenMP teams of two workers then share
  // the cores; libgomp shortens its spinning when more threads than cores are busy.
  const int omp_threads = s.pipeline->config().num_threads;
  s.pipelines_running = workers;
  if (s.options.warm_up) {
    try {
      s.stand_in = StandInFrameSet(s.pipeline->rig(), s.pipeline->backgrounds_mm());
    } catch (const std::exception& e) {
      std::lock_guard<std::mutex> stats(s.stats_mutex);
      s.WarnLocked(std::string("warm-up: ") + e.what() + " (capture goes on)");
    }
  }
  std::vector<std::thread> pipeline_threads;
  for (int w = 0; w < workers; ++w) pipeline_threads.emplace_back([&s, omp_threads] { s.PipelineLoop(omp_threads); });
  // The source is read (a paused one started) once every pipeline thread is warm, so that
  // no frame set waits on the warm-up; capture's clock starts there.
  {
    std::unique_lock<std::mutex> lock(s.sets_mutex);
    s.sets_changed.wait(lock, [&] { return s.pipelines_warm == workers; });
  }
  const Clock::time_point start = Clock::now();
  std::vector<int64_t> received_before(n, 0);
  auto received_now = [&] {
    const std::vector<capture::SensorCounters> c = s.source.counters();
    std::vector<int64_t> out(n, 0);
    for (int i = 0; i < n; ++i) out[i] = c.at(s.source_index[i]).received;
    return out;
  };
  received_before = received_now();
  const std::vector<int64_t> received_at_start = received_before;

  auto fill_counts = [&](LiveStatus* st) {
    const std::vector<capture::SensorCounters> c = s.source.counters();
    const std::vector<capture::SensorState> states = s.source.states();
    st->sensors = s.names;
    for (int i = 0; i < n; ++i) {
      const capture::SensorCounters& k = c.at(s.source_index[i]);
      st->dropped_frames += k.dropped_queue + k.gaps + k.corrupt;
      st->late_frames += k.late + k.duplicate;
      if (states.at(s.source_index[i]) == capture::SensorState::kLost) st->lost_sensors.push_back(s.names[i]);
    }
    st->frame_sets = s.frame_sets;
    st->processed = s.processed;
    st->skipped = s.skipped;
    st->light_heading = s.light_heading;
    st->incomplete = s.incomplete;
    st->lines_written = s.lines_written;
    st->lines_dropped = s.lines_dropped;
    st->pipeline_errors = s.pipeline_errors;
  };

  std::thread source_thread([&] { s.SourceLoop(); });
  std::thread writer_thread([&] { s.WriterLoop(); });

  LiveSummary summary;
  Clock::time_point last_status = start;
  int64_t lines_before = 0;
  for (;;) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    bool writer_done = false, limit = false;
    {
      std::lock_guard<std::mutex> lock(s.lines_mutex);
      writer_done = s.writer_done;
    }
    {
      std::lock_guard<std::mutex> lock(s.sets_mutex);
      limit = s.limit_reached;
    }
    bool outputs_failed = false;
    {
      std::lock_guard<std::mutex> lock(s.stats_mutex);
      outputs_failed = s.outputs_failed;
    }
    if (outputs_failed) {
      summary.stop_reason = "outputs failed";
      break;
    }
    if (writer_done) {
      summary.stop_reason = limit ? "frame limit" : "source ended";
      break;
    }
    if (stop && stop()) {
      summary.stop_reason = "stop requested";
      break;
    }
    if (s.options.seconds > 0 && SecondsSince(start) >= s.options.seconds) {
      summary.stop_reason = "time limit";
      break;
    }
    const double since = std::chrono::duration<double>(Clock::now() - last_status).count();
    if (since * 1000.0 >= s.options.status_interval_ms) {
      LiveStatus st;
      st.elapsed_s = SecondsSince(start);
      st.interval_s = since;
      const std::vector<int64_t> received = received_now();
      for (int i = 0; i < n; ++i) st.input_fps.push_back(static_cast<double>(received[i] - received_before[i]) / since);
      received_before = received;
      {
        std::lock_guard<std::mutex> lock(s.stats_mutex);
        fill_counts(&st);
        st.output_fps = static_cast<double>(s.lines_written - lines_before) / since;
        lines_before = s.lines_written;
        st.stage_ms = MeanStages(s.stage_sum_interval, s.processed_interval);
        s.stage_sum_interval = {};
        s.processed_interval = 0;
        st.latency_median_ms = s.latency_interval.Percentile(0.5);
        st.latency_p99_ms = s.latency_interval.Percentile(0.99);
        s.latency_interval.Clear();
        st.warnings.swap(s.warnings);
      }
      last_status = Clock::now();
      if (on_status) on_status(st);
    }
  }
  // A stop ends the source, the pipeline after the sets already formed; the writer then writes
  // every line already made, so nothing computed is lost.
  if (summary.stop_reason != "source ended" && summary.stop_reason != "frame limit") s.stopping = true;
  s.sets_changed.notify_all();
  source_thread.join();
  for (std::thread& t : pipeline_threads) t.join();
  writer_thread.join();

  bool ok = true;
  if (s.file && !s.file->Close()) {
    ok = false;
    std::lock_guard<std::mutex> lock(s.stats_mutex);
    if (!s.file_failed_reported) s.WarnLocked(s.file->error());
  }
  if (s.udp && s.udp->failed() > 0) ok = false;

  LiveStatus& t = summary.totals;
  t.elapsed_s = SecondsSince(start);
  t.interval_s = t.elapsed_s;
  const std::vector<int64_t> received = received_now();
  for (int i = 0; i < n; ++i) {
    t.input_fps.push_back(static_cast<double>(received[i] - received_at_start[i]) / std::max(1e-9, t.elapsed_s));
  }
  {
    std::lock_guard<std::mutex> lock(s.stats_mutex);
    fill_counts(&t);
    t.output_fps = static_cast<double>(s.lines_written) / std::max(1e-9, t.elapsed_s);
    t.stage_ms = MeanStages(s.stage_sum_total, s.processed);
    t.latency_median_ms = s.latency_total.Percentile(0.5);
    t.latency_p99_ms = s.latency_total.Percentile(0.99);
    summary.latency_max_ms = s.latency_total.max_ms();
    t.warnings = s.all_warnings;
  }
  // In the pipeline's sensor order, as the totals' names.
  const std::vector<capture::SensorCounters> counters = s.source.counters();
  for (int i = 0; i < n; ++i) summary.counters.push_back(counters.at(s.source_index[i]));
  for (capture::SensorEvent e : s.source.events()) {
    const auto it = std::find(s.source_index.begin(), s.source_index.end(), e.sensor);
    e.sensor = it == s.source_index.end() ? -1 : static_cast<int>(it - s.source_index.begin());
    summary.events.push_back(e);
  }
  summary.outputs_ok = ok && t.lines_dropped == 0;
  return summary;
}

std::string FormatStatusLine(const LiveStatus& s) {
  std::ostringstream out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "[%7.1f s] in", s.elapsed_s);
  out << buf;
  for (double f : s.input_fps) {
    std::snprintf(buf, sizeof buf, " %.1f", f);
    out << buf;
  }
  std::snprintf(buf, sizeof buf,
                " fps | out %.1f fps | seg %.1f carve %.1f turn %.1f cls %.1f jnt %.1f = %.1f ms | latency %.0f/%.0f ms",
                s.output_fps, s.stage_ms.segment, s.stage_ms.carve, s.stage_ms.turn, s.stage_ms.classify,
                s.stage_ms.joints, s.stage_ms.total, s.latency_median_ms, s.latency_p99_ms);
  out << buf << " | skipped " << s.skipped << " dropped " << s.dropped_frames << " late " << s.late_frames;
  if (s.light_heading > 0) out << " | light heading " << s.light_heading;
  if (!s.lost_sensors.empty()) {
    out << " | LOST:";
    for (const std::string& l : s.lost_sensors) out << ' ' << l;
  }
  return out.str();
}

std::string FormatSummary(const LiveSummary& s) {
  const LiveStatus& t = s.totals;
  std::ostringstream out;
  char buf[512];
  std::snprintf(buf, sizeof buf, "capture stopped (%s) after %.1f s\n", s.stop_reason.c_str(), t.elapsed_s);
  out << buf;
  std::snprintf(buf, sizeof buf,
                "  frame sets: %lld formed, %lld processed (%lld without every sensor), %lld skipped (pipeline busy), "
                "%lld failed\n",
                static_cast<long long>(t.frame_sets), static_cast<long long>(t.processed),
                static_cast<long long>(t.incomplete), static_cast<long long>(t.skipped),
                static_cast<long long>(t.pipeline_errors));
  out << buf;
  if (t.light_heading > 0) {
    std::snprintf(buf, sizeof buf,
                  "  heading: %lld frame sets followed on the earlier axis alone, the pipeline being behind "
                  "(--heading-search)\n",
                  static_cast<long long>(t.light_heading));
    out << buf;
  }
  std::snprintf(buf, sizeof buf, "  lines: %lld written (%.1f a second), %lld dropped\n",
                static_cast<long long>(t.lines_written), t.output_fps, static_cast<long long>(t.lines_dropped));
  out << buf;
  std::snprintf(buf, sizeof buf,
                "  per frame set (mean): segment %.2f, carve %.2f, turn %.2f, classify %.2f, joints %.2f, total %.2f ms\n",
                t.stage_ms.segment, t.stage_ms.carve, t.stage_ms.turn, t.stage_ms.classify, t.stage_ms.joints,
                t.stage_ms.total);
  out << buf;
  std::snprintf(buf, sizeof buf, "  latency (last frame in to line out): median %.1f, p99 %.1f, max %.1f ms\n",
                t.latency_median_ms, t.latency_p99_ms, s.latency_max_ms);
  out << buf;
  for (size_t i = 0; i < t.sensors.size() && i < s.counters.size(); ++i) {
    const capture::SensorCounters& c = s.counters[i];
    std::snprintf(buf, sizeof buf,
                  "  %s: %.1f fps in, %lld received, %lld delivered, %lld dropped, %lld gaps, %lld late, %lld duplicate, "
                  "%lld corrupt, %lld sets missed, %lld losses, %lld reconnects\n",
                  t.sensors[i].c_str(), i < t.input_fps.size() ? t.input_fps[i] : 0.0,
                  static_cast<long long>(c.received), static_cast<long long>(c.delivered),
                  static_cast<long long>(c.dropped_queue), static_cast<long long>(c.gaps),
                  static_cast<long long>(c.late), static_cast<long long>(c.duplicate),
                  static_cast<long long>(c.corrupt), static_cast<long long>(c.missing + c.absent_lost),
                  static_cast<long long>(c.losses), static_cast<long long>(c.reconnects));
    out << buf;
  }
  for (const capture::SensorEvent& e : s.events) {
    const std::string who = e.sensor >= 0 && e.sensor < static_cast<int>(t.sensors.size()) ? t.sensors[e.sensor]
                                                                                          : std::to_string(e.sensor);
    std::snprintf(buf, sizeof buf, "  event at %.3f s: %s %s", 1e-6 * static_cast<double>(e.time_us), who.c_str(),
                  capture::EventKindName(e.kind));
    out << buf << (e.detail.empty() ? "" : " (" + e.detail + ")") << "\n";
  }
  for (const std::string& w : t.warnings) out << "  warning: " << w << "\n";
  return out.str();
}

}  // namespace voxmocap::live
