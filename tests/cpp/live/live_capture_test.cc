// The live capture loop end to end on rendered frames: from a dataset folder and from the
// simulated Xtion driver through real OpenNI2, against the offline pipeline on the same
// frames; lost sensors, stop requests, failing outputs and refused models.
#include "voxmocap/live/live_capture.h"

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "live_scene.h"
#include "test_sizes.h"
#include "voxmocap/live/capture_session.h"
#include "voxmocap/live/line_outputs.h"
#include "voxmocap/live/skeleton_line.h"
#include "voxmocap/live/summary_json.h"
#include "voxmocap/pipeline/model_settings.h"

namespace voxmocap::live {
namespace {

using nlohmann::json;
using testing::LiveScene;
using testing::ReadLines;
using testing::WriteLiveScene;
using testing::WriteModel;

const LiveScene& Scene() {
  static const LiveScene scene = WriteLiveScene("live_scene", 12);
  return scene;
}

CaptureSessionOptions DatasetOptions(const std::string& out) {
  CaptureSessionOptions o;
  o.model_path = WriteModel(Scene().path);
  o.source = Scene().path;
  o.realtime = false;
  o.loop.out_path = out;
  o.loop.status_interval_ms = 50;
  return o;
}

// What the offline pipeline makes of frame f, as a line.
std::string OfflineLine(const SkeletonPipeline& pipeline, int f) {
  std::vector<DepthView> views;
  for (size_t s = 0; s < Scene().rig.sensors.size(); ++s) {
    const Intrinsics& k = Scene().rig.sensors[s].intrinsics;
    views.push_back({Scene().depth[f][s].data(), k.width, k.height});
  }
  SkeletonLineHeader h;
  h.timestamp_us = Scene().frame_set_times_us[f];
  h.frame = f;
  h.sensors = {"xtion1", "xtion2", "xtion3"};
  return SkeletonLine(h, pipeline.Process(views).skeletons);
}

TEST(SkeletonLine, HoldsEveryJointByNameWithNullWhereNotFound) {
  PersonSkeleton p;
  p.person_id = 3;
  p.joints[0].found = true;
  p.joints[0].position_m = {0.1234564, -2.0, 1.5};
  p.joints[0].confidence = 0.876549;
  SkeletonLineHeader h{1234, 7, {"a"}, {"b"}};
  const std::string line = SkeletonLine(h, {p});
  ASSERT_EQ(line.back(), '\n');
  const json j = json::parse(line);
  EXPECT_EQ(j["timestamp_us"], 1234);
  EXPECT_EQ(j["frame"], 7);
  EXPECT_EQ(j["sensors"], json::array({"a"}));
  EXPECT_EQ(j["missing_sensors"], json::array({"b"}));
  const json& person = j["persons"][0];
  EXPECT_EQ(person["id"], 3);
  EXPECT_EQ(person["joints"].size(), static_cast<size_t>(kNumJoints));
  EXPECT_NEAR(person["joints"][kJointNames[0]][0].get<double>(), 0.123456, 1e-12);
  EXPECT_EQ(person["joints"][kJointNames[0]][1].get<double>(), -2.0);
  EXPECT_NEAR(person["confidence"][kJointNames[0]].get<double>(), 0.8765, 1e-12);
  EXPECT_TRUE(person["joints"][kJointNames[1]].is_null());
  EXPECT_EQ(person["confidence"][kJointNames[1]].get<double>(), 0.0);
}

TEST(LatencyHistogram, PercentilesToATenthOfAMillisecond) {
  LatencyHistogram h;
  EXPECT_TRUE(std::isnan(h.Percentile(0.5)));
  for (int i = 1; i <= 100; ++i) h.Add(i);
  h.Add(5000);  // beyond the last bin: counted, and the maximum kept
  EXPECT_NEAR(h.Percentile(0.5), 51, 0.1);
  EXPECT_NEAR(h.Percentile(0.99), 100, 0.1);
  EXPECT_EQ(h.max_ms(), 5000);
  EXPECT_EQ(h.Percentile(1.0), 5000);
}

TEST(JsonlFile, AFullDiskIsReportedAndTheFileTakesNoMoreLines) {
  JsonlFile full("/dev/full");
  EXPECT_FALSE(full.Write(std::string(100000, 'x') + "\n"));
  EXPECT_TRUE(full.failed());
  EXPECT_NE(full.error().find("No space left"), std::string::npos) << full.error();
  EXPECT_FALSE(full.Write("{}\n"));
  EXPECT_THROW(JsonlFile("/no/such/folder/skeletons.jsonl"), std::runtime_error);
}

TEST(UdpPeer, SendsEachLineAsADatagramAndSurvivesAClosedPeer) {
  EXPECT_THROW(UdpPeer("localhost"), std::invalid_argument);
  EXPECT_THROW(UdpPeer("localhost:0"), std::invalid_argument);
  EXPECT_THROW(UdpPeer("localhost:http"), std::invalid_argument);
  EXPECT_THROW(UdpPeer("no-such-host.invalid:5000"), std::runtime_error);

  const int rx = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  socklen_t len = sizeof addr;
  ASSERT_EQ(::getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len), 0);
  const int port = ntohs(addr.sin_port);
  UdpPeer peer("127.0.0.1:" + std::to_string(port));
  ASSERT_TRUE(peer.Send("{\"frame\":1}\n"));
  char buf[256];
  const ssize_t n = ::recv(rx, buf, sizeof buf, 0);
  ASSERT_GT(n, 0);
  EXPECT_EQ(std::string(buf, n), "{\"frame\":1}\n");
  ::close(rx);
  // Nobody listens now: sends are refused by the kernel's ICMP replies, counted, never fatal.
  for (int i = 0; i < 5; ++i) {
    peer.Send("{}\n");
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_GT(peer.refused(), 0);
  EXPECT_NE(peer.error().find("refused"), std::string::npos);
}

TEST(LiveCapture, FromADatasetEveryFrameSetGivesTheOfflineLine) {
  const std::string out = Scene().path + "/afap.jsonl";
  CaptureSession session(DatasetOptions(out), nullptr, nullptr);
  int statuses = 0;
  const LiveSummary s = session.Run(nullptr, [&](const LiveStatus&) { ++statuses; });
  EXPECT_EQ(s.stop_reason, "source ended");
  EXPECT_EQ(s.totals.frame_sets, Scene().num_frames);
  EXPECT_EQ(s.totals.processed, Scene().num_frames);
  EXPECT_EQ(s.totals.skipped, 0);
  EXPECT_TRUE(s.outputs_ok);
  const std::vector<std::string> lines = ReadLines(out);
  ASSERT_EQ(static_cast<int>(lines.size()), Scene().num_frames);
  int persons = 0;
  for (int f = 0; f < Scene().num_frames; ++f) {
    EXPECT_EQ(lines[f] + "\n", OfflineLine(session.pipeline(), f)) << "frame " << f;
    persons += static_cast<int>(json::parse(lines[f])["persons"].size());
  }
  EXPECT_EQ(persons, Scene().num_frames) << "one person a frame";
  EXPECT_GT(s.totals.stage_ms.total, 0);
  EXPECT_GE(s.totals.latency_median_ms, 0);
  const json summary = json::parse(SummaryToJson(s));
  EXPECT_EQ(summary["processed"], Scene().num_frames);
  EXPECT_EQ(summary["sensors"].size(), 3u);
}

// Two pipeline threads side by side: every frame set still gives the offline line, and the
// lines leave in the order of the frame sets; a stop mid-run still closes on a whole line.
TEST(LiveCapture, TwoPipelineWorkersGiveTheOfflineLinesInOrder) {
  const std::string out = Scene().path + "/two_workers.jsonl";
  CaptureSessionOptions o = DatasetOptions(out);
  o.loop.pipeline_workers = 2;
  CaptureSession session(o, nullptr, nullptr);
  const LiveSummary s = session.Run(nullptr, nullptr);
  EXPECT_EQ(s.stop_reason, "source ended");
  EXPECT_EQ(s.totals.processed, Scene().num_frames);
  EXPECT_EQ(s.totals.skipped, 0);
  const std::vector<std::string> lines = ReadLines(out);
  ASSERT_EQ(static_cast<int>(lines.size()), Scene().num_frames);
  for (int f = 0; f < Scene().num_frames; ++f) EXPECT_EQ(lines[f] + "\n", OfflineLine(session.pipeline(), f)) << f;

  const std::string stopped = Scene().path + "/two_workers_stopped.jsonl";
  CaptureSessionOptions paced = DatasetOptions(stopped);
  paced.realtime = true;
  paced.loop.pipeline_workers = 2;
  CaptureSession paced_session(paced, nullptr, nullptr);
  const auto start = std::chrono::steady_clock::now();
  const LiveSummary t = paced_session.Run(
      [&] { return std::chrono::steady_clock::now() - start > std::chrono::milliseconds(150); }, nullptr);
  EXPECT_EQ(t.stop_reason, "stop requested");
  const std::vector<std::string> kept = ReadLines(stopped);
  EXPECT_EQ(static_cast<int64_t>(kept.size()), t.totals.lines_written);
  int64_t previous = -1;
  for (const std::string& l : kept) {
    const int64_t frame = json::parse(l)["frame"];
    EXPECT_GT(frame, previous);
    previous = frame;
  }
  LiveCaptureOptions bad;
  bad.pipeline_workers = 0;
  EXPECT_THROW(bad.Validate(), std::invalid_argument);
}

// --heading-search light follows every frame set on the earlier axis alone and says so;
// adaptive, with no set skipped, never does.
TEST(LiveCapture, TheLightHeadingSearchIsCountedWhereItRan) {
  ASSERT_GT(CaptureSession(DatasetOptions(""), nullptr, nullptr).pipeline().config().heading_axes_followed, 1)
      << "with one followed axis there is no lighter search to count";
  for (const HeadingSearch search : {HeadingSearch::kLight, HeadingSearch::kAdaptive}) {
    SCOPED_TRACE(HeadingSearchName(search));
    CaptureSessionOptions o = DatasetOptions(Scene().path + "/heading_" + HeadingSearchName(search) + ".jsonl");
    o.loop.heading_search = search;
    CaptureSession session(o, nullptr, nullptr);
    const LiveSummary s = session.Run(nullptr, nullptr);
    EXPECT_EQ(s.totals.processed, Scene().num_frames);
    EXPECT_EQ(s.totals.skipped, 0);
    const int64_t expected = search == HeadingSearch::kLight ? Scene().num_frames : 0;
    EXPECT_EQ(s.totals.light_heading, expected);
    EXPECT_EQ(json::parse(SummaryToJson(s))["light_heading"], expected);
    EXPECT_EQ(FormatSummary(s).find("earlier axis alone") != std::string::npos, expected > 0) << FormatSummary(s);
  }
}

TEST(LiveCapture, AStopRequestClosesTheFileOnAWholeLine) {
  const std::string out = Scene().path + "/stopped.jsonl";
  CaptureSessionOptions o = DatasetOptions(out);
  o.realtime = true;  // paced at 30 Hz: the stop comes mid-run
  CaptureSession session(o, nullptr, nullptr);
  const auto start = std::chrono::steady_clock::now();
  const LiveSummary s = session.Run(
      [&] { return std::chrono::steady_clock::now() - start > std::chrono::milliseconds(150); }, nullptr);
  EXPECT_EQ(s.stop_reason, "stop requested");
  EXPECT_LT(s.totals.frame_sets, Scene().num_frames);
  EXPECT_EQ(s.totals.processed + s.totals.skipped, s.totals.frame_sets);
  const std::vector<std::string> lines = ReadLines(out);
  EXPECT_EQ(static_cast<int64_t>(lines.size()), s.totals.lines_written);
  for (const std::string& l : lines) EXPECT_NO_THROW(json::parse(l));

  // As fast as possible the source always has the next set formed and waiting when the stop
  // comes: it is processed too, never counted as skipped nor lost.
  const std::string fast_out = Scene().path + "/stopped_fast.jsonl";
  CaptureSessionOptions fo = DatasetOptions(fast_out);
  std::atomic<int> written{0};
  fo.loop.on_line = [&](const std::string&) { ++written; };
  CaptureSession fast(fo, nullptr, nullptr);
  const LiveSummary f = fast.Run([&] { return written.load() >= 2; }, nullptr);
  EXPECT_EQ(f.stop_reason, "stop requested");
  EXPECT_LT(f.totals.frame_sets, Scene().num_frames);
  EXPECT_EQ(f.totals.skipped, 0);
  EXPECT_EQ(f.totals.processed, f.totals.frame_sets);
  EXPECT_EQ(static_cast<int64_t>(ReadLines(fast_out).size()), f.totals.frame_sets);
}

TEST(LiveCapture, AFailingFileEndsCaptureCleanly) {
  CaptureSession session(DatasetOptions("/dev/full"), nullptr, nullptr);
  const LiveSummary s = session.Run(nullptr, nullptr);
  EXPECT_EQ(s.stop_reason, "outputs failed");
  EXPECT_FALSE(s.outputs_ok);
  ASSERT_FALSE(s.totals.warnings.empty());
  EXPECT_NE(s.totals.warnings[0].find("No space left"), std::string::npos) << s.totals.warnings[0];
}

TEST(LiveCapture, ABadModelIsRefusedBeforeAnySensorIsOpened) {
  CaptureSessionOptions o = DatasetOptions(Scene().path + "/never.jsonl");
  o.source = "/no/such/source";  // would fail too, but the model is checked first
  const std::string corrupt = Scene().path + "/corrupt.vxf";
  {
    std::ifstream in(o.model_path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    bytes[bytes.size() / 2] ^= 0x5a;
    std::ofstream(corrupt, std::ios::binary) << bytes;
  }
  auto message = [&](const CaptureSessionOptions& opts) {
    try {
      CaptureSession session(opts, nullptr, nullptr);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CaptureSessionOptions c = o;
  c.model_path = corrupt;
  EXPECT_NE(message(c).find("checksum"), std::string::npos) << message(c);
  c.model_path = Scene().path + "/missing.vxf";
  EXPECT_NE(message(c).find("missing.vxf"), std::string::npos) << message(c);
  c = o;
  c.voxel_size_m = 0.02;
  EXPECT_NE(message(c).find("trained on 1 cm voxels"), std::string::npos) << message(c);
  c = DatasetOptions(Scene().path + "/never.jsonl");
  c.record_folder = Scene().path + "/rec";
  EXPECT_NE(message(c).find("--record records the devices"), std::string::npos) << message(c);
  c = DatasetOptions(Scene().path + "/never.jsonl");
  c.source = "devices";
  EXPECT_NE(message(c).find("--rig"), std::string::npos) << message(c);
}

TEST(LiveCapture, ASimulatedSensorLostAndBackLeavesFlaggedLinesAndTheOthersWhole) {
  // At the sensors' pace, looping the scene: the frames xtion2 would have sent while
  // unplugged are never sent. (Devices read one frame a read, as fast as possible, resume
  // where they stopped, and a loss costs nothing.) Under a test time scale the sensors run
  // that much slower and every wall-clock setting is that much longer (test_sizes.h).
  using voxmocap::testing::ScaledMs;
  const double scale = voxmocap::testing::TestTimeScale();
  testing::ConfigureSimDriver(
      Scene(), "realtime",
      R"({"xtion2": {"disconnect_after_frames": 4, "reconnect_after_ms": )" + std::to_string(ScaledMs(1000)) + "}}",
      true, 1.0 / scale);
  CaptureSessionOptions o = DatasetOptions(Scene().path + "/lost.jsonl");
  o.realtime = true;
  o.rig_path = Scene().path + "/rig.json";
  o.source = "devices";
  o.background = Scene().path;  // the dataset's empty room
  o.loop.seconds = 4 * scale;
  o.threads = 1;  // a core left to the sensors' threads: late frames would blur what is tested
  o.source_options.lost_timeout_ms = ScaledMs(200);
  o.source_options.reconnect_interval_ms = ScaledMs(50);
  CaptureSession session(o, nullptr, nullptr);
  const LiveSummary s = session.Run(nullptr, nullptr);
  EXPECT_EQ(s.stop_reason, "time limit");
  const std::vector<std::string> lines = ReadLines(o.loop.out_path);
  int flagged = 0, whole_after = 0;
  for (const std::string& l : lines) {
    const json j = json::parse(l);
    if (j["missing_sensors"] == json::array({"xtion2"})) {
      ++flagged;
      EXPECT_EQ(j["sensors"], json::array({"xtion1", "xtion3"}));
      EXPECT_EQ(j["persons"].size(), 1u) << "skeletons from the two others";
    } else if (j["missing_sensors"].empty() && flagged > 0) {
      ++whole_after;
    }
  }
  EXPECT_GT(flagged, 0) << "frame sets without the lost sensor";
  EXPECT_GT(whole_after, 0) << "the sensor rejoined";
  EXPECT_GE(s.counters[1].losses, 1);
  EXPECT_GE(s.counters[1].reconnects, 1);
  for (int k : {0, 2}) {
    const capture::SensorCounters& c = s.counters[k];
    EXPECT_EQ(c.losses, 0) << "sensor " << k;
    // The frames of a sensor that stayed went into frame sets (but for a few late ones on a
    // busy machine, and those still queued at the stop).
    EXPECT_GE(c.delivered, c.received * 9 / 10) << "sensor " << k;
  }
  const int64_t complete = std::count_if(lines.begin(), lines.end(), [](const std::string& l) {
    return json::parse(l)["missing_sensors"].empty();
  });
  EXPECT_EQ(s.totals.incomplete, static_cast<int64_t>(lines.size()) - complete);
  ::unsetenv("VOXMOCAP_SIMXTION_CONFIG");
}

}  // namespace
}  // namespace voxmocap::live
