// The sensor layer end to end with real OpenNI2: the simulated Xtion driver built in this
// tree is loaded by OpenNI2 from the build's OpenNI2 folder (cpp/drivers/CMakeLists.txt),
// its devices stream a dataset written here, and what comes out of synchronisation,
// recording and playback is compared with the dataset's frames bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <thread>

#include "sim_dataset.h"
#include "voxmocap/capture/dataset_source.h"
#include "voxmocap/capture/openni_source.h"
#include "voxmocap/capture/recording.h"

namespace voxmocap::capture {
namespace {

using testing::ConfigureSimDriver;
using testing::SimDataset;
using testing::WriteSimDataset;

SourceOptions Options(int lost_timeout_ms = 1000) {
  SourceOptions o;
  o.lost_timeout_ms = lost_timeout_ms;
  o.playback_speed = std::nan("");  // the driver's configured pacing
  return o;
}

// Every frame set until the source ends (or `limit` sets, or a stall of timeout_ms).
std::vector<FrameSet> Drain(Source& source, size_t limit = 1000, int timeout_ms = 5000) {
  std::vector<FrameSet> sets;
  while (sets.size() < limit) {
    auto set = source.Next(timeout_ms);
    if (!set) break;
    sets.push_back(std::move(*set));
  }
  return sets;
}

void ExpectFrame(const SimDataset& d, const FrameSet& set, int sensor, int frame) {
  ASSERT_TRUE(set.present[sensor]) << "set " << set.index << " sensor " << sensor;
  const CapturedFrame& f = set.frames[sensor];
  EXPECT_EQ(f.device_timestamp_us, d.timestamps_us[sensor][frame]) << "sensor " << sensor << " frame " << frame;
  EXPECT_EQ(f.timestamp_us, d.timestamps_us[sensor][frame] + d.rig.sensors[sensor].time_offset_us);
  if (f.depth_mm != d.depth[sensor][frame]) {
    int differ = 0, first = -1;
    for (size_t i = 0; i < f.depth_mm.size() && i < d.depth[sensor][frame].size(); ++i) {
      if (f.depth_mm[i] != d.depth[sensor][frame][i]) {
        ++differ;
        if (first < 0) first = static_cast<int>(i);
      }
    }
    ADD_FAILURE() << "sensor " << sensor << " frame " << frame << " differs in " << differ << " pixels, first at "
                  << first;
  }
}

TEST(SimXtion, DevicesAreListedWithSerialsFromSensorNames) {
  const SimDataset d = WriteSimDataset("list", 3, 2);
  ConfigureSimDriver(d, "manual");
  const auto devices = ListDevices();
  std::vector<DeviceInfo> sim;
  for (const auto& dev : devices) {
    if (dev.uri.rfind("simxtion://", 0) == 0) sim.push_back(dev);
  }
  ASSERT_EQ(sim.size(), 3u);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(sim[s].uri, "simxtion://xtion" + std::to_string(s + 1));
    EXPECT_EQ(sim[s].serial, "xtion" + std::to_string(s + 1));
    EXPECT_EQ(sim[s].vendor, "voxmocap");
    EXPECT_EQ(sim[s].name, "Simulated Xtion");
  }
}

TEST(SimXtion, WithoutConfigurationTheDriverPresentsNothing) {
  ::unsetenv("VOXMOCAP_SIMXTION_CONFIG");
  for (const auto& dev : ListDevices()) EXPECT_NE(dev.uri.rfind("simxtion://", 0), 0u) << dev.uri;
}

TEST(Capture, FrameSetsEqualTheDatasetBitForBitInOrder) {
  SimDataset d = WriteSimDataset("bitexact", 3, 12);
  d.rig.sensors[1].time_offset_us = -1000;  // puts sensor 2 on sensor 1's clock
  ConfigureSimDriver(d, "manual");
  auto source = OpenDevices(d.rig, Options());
  const auto bindings = source->bindings();
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(bindings[s].uri, "simxtion://xtion" + std::to_string(s + 1));
    EXPECT_EQ(bindings[s].how, "enumeration order");
    EXPECT_NEAR(bindings[s].horizontal_fov_rad, 2 * std::atan(320 / 570.3), 1e-3);
  }
  const auto sets = Drain(*source);
  ASSERT_EQ(sets.size(), 12u);
  for (int f = 0; f < 12; ++f) {
    EXPECT_TRUE(sets[f].complete());
    for (int s = 0; s < 3; ++s) ExpectFrame(d, sets[f], s, f);
    EXPECT_EQ(sets[f].frames[0].frame_index, f + 1);
  }
  EXPECT_EQ(sets[0].spread_us, 2000);  // stamps 5000, 5000 (6000 - 1000), 7000
  EXPECT_TRUE(source->finished());
  for (const auto& c : source->counters()) {
    EXPECT_EQ(c.received, 12);
    EXPECT_EQ(c.delivered, 12);
    EXPECT_EQ(c.dropped_queue + c.late + c.duplicate + c.corrupt + c.missing, 0);
  }
}

TEST(Capture, RigNamesDevicesBySerialAndRefusesAnUnknownOne) {
  SimDataset d = WriteSimDataset("serials", 3, 3);
  ConfigureSimDriver(d, "manual");
  Rig rig = d.rig;
  rig.sensors[0].device = "xtion3";
  rig.sensors[2].device = "simxtion://xtion1";
  {
    auto source = OpenDevices(rig, Options());
    const auto b = source->bindings();
    EXPECT_EQ(b[0].uri, "simxtion://xtion3");
    EXPECT_EQ(b[0].how, "serial");
    EXPECT_EQ(b[1].uri, "simxtion://xtion2");
    EXPECT_EQ(b[1].how, "enumeration order");
    EXPECT_EQ(b[2].uri, "simxtion://xtion1");
    EXPECT_EQ(b[2].how, "uri");
  }
  rig.sensors[1].device = "XTION-404";
  try {
    OpenDevices(rig, Options());
    FAIL() << "an unknown serial must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'XTION-404'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("xtion2"), std::string::npos) << e.what();
  }
}

TEST(Capture, ADeviceLostAtFrameKLeavesTheOthersWhole) {
  const SimDataset d = WriteSimDataset("lost", 3, 12);
  ConfigureSimDriver(d, "manual", R"({"xtion2": {"disconnect_after_frames": 5}})");
  SourceOptions o = Options();
  o.reconnect_interval_ms = 50;
  auto source = OpenDevices(d.rig, o);
  const auto sets = Drain(*source, 12);
  ASSERT_EQ(sets.size(), 12u);
  for (int f = 0; f < 12; ++f) {
    ExpectFrame(d, sets[f], 0, f);
    ExpectFrame(d, sets[f], 2, f);
    if (f < 5) {
      ExpectFrame(d, sets[f], 1, f);
    } else {
      EXPECT_FALSE(sets[f].present[1]) << "set " << f;
      EXPECT_FALSE(sets[f].complete());
    }
  }
  bool reported = false;
  for (const auto& e : source->events()) {
    if (e.sensor == 1 && e.kind == SensorEvent::Kind::kLost) {
      reported = true;
      // OpenNI2 reports the unplugging on its own thread: the event may overtake the last
      // frame still on its way to the reader (seen under ctest -j2), never an earlier one.
      EXPECT_GE(e.last_timestamp_us, d.timestamps_us[1][3]);
      EXPECT_LE(e.last_timestamp_us, d.timestamps_us[1][4]);
      EXPECT_EQ(e.detail, "device unplugged");
      EXPECT_GE(e.time_us, 0);
    }
  }
  EXPECT_TRUE(reported);
  EXPECT_EQ(source->states()[1], SensorState::kLost);
  EXPECT_EQ(source->counters()[1].losses, 1);
}

TEST(Capture, AnUnpluggedDeviceIsReopenedWhenItComesBack) {
  const SimDataset d = WriteSimDataset("reconnect", 2, 45);
  ConfigureSimDriver(d, "realtime", R"({"xtion2": {"disconnect_after_frames": 6, "reconnect_after_ms": 300}})");
  SourceOptions o = Options();
  o.reconnect_interval_ms = 50;
  // Real time on a loaded machine: readers may lag each other by more than the default
  // two frame periods; this test is about reconnection, not about that wait.
  o.sync.max_wait_us = 1'000'000;
  auto source = OpenDevices(d.rig, o);
  const auto sets = Drain(*source, 1000, 3000);
  ASSERT_GE(sets.size(), 40u);
  int after = 0;
  for (const auto& set : sets) {
    EXPECT_TRUE(set.present[0]);
    if (set.present[1] && set.frames[1].frame_index > 6) ++after;
  }
  EXPECT_GT(after, 10) << "xtion2 must deliver again after it is plugged back in";
  const auto c = source->counters()[1];
  EXPECT_EQ(c.losses, 1);
  EXPECT_EQ(c.reconnects, 1);
}

TEST(Capture, AStallPastTheTimeoutMarksTheSensorLostAndTheOthersGoOn) {
  const SimDataset d = WriteSimDataset("stall", 3, 12);
  ConfigureSimDriver(d, "manual", R"({"xtion3": {"stall_at_frame": 4, "stall_ms": 1500}})");
  SourceOptions o = Options(/*lost_timeout_ms=*/400);
  o.reconnect = false;
  auto source = OpenDevices(d.rig, o);
  const auto sets = Drain(*source, 12);
  ASSERT_EQ(sets.size(), 12u);
  for (int f = 0; f < 12; ++f) {
    ExpectFrame(d, sets[f], 0, f);
    ExpectFrame(d, sets[f], 1, f);
    if (f < 4) ExpectFrame(d, sets[f], 2, f);
  }
  // After the stall its old frames arrive after their sets went: late, dropped.
  for (int i = 0; i < 100 && source->counters()[2].late + source->counters()[2].delivered < 12; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    source->Next(0);
  }
  const auto events = source->events();
  bool lost = false, recovered = false;
  for (const auto& e : events) {
    if (e.sensor != 2) continue;
    if (e.kind == SensorEvent::Kind::kLost) {
      lost = true;
      EXPECT_EQ(e.detail, "no frame for 400 ms");
      EXPECT_EQ(e.last_timestamp_us, d.timestamps_us[2][3]);
    }
    if (e.kind == SensorEvent::Kind::kRecovered) recovered = true;
  }
  EXPECT_TRUE(lost);
  EXPECT_TRUE(recovered);
  const auto c = source->counters()[2];
  EXPECT_EQ(c.delivered, 4);
  EXPECT_GE(c.late, 1);
}

TEST(Capture, ACorruptFrameIsSkippedAndCounted) {
  const SimDataset d = WriteSimDataset("corrupt", 3, 8);
  ConfigureSimDriver(d, "manual", R"({"xtion1": {"corrupt_frames": [3]}})");
  auto source = OpenDevices(d.rig, Options());
  const auto sets = Drain(*source);
  ASSERT_EQ(sets.size(), 8u);
  for (int f = 0; f < 8; ++f) {
    for (int s = 0; s < 3; ++s) {
      if (s == 0 && f == 3) {
        EXPECT_FALSE(sets[f].present[0]);
      } else {
        ExpectFrame(d, sets[f], s, f);
      }
    }
  }
  EXPECT_EQ(source->counters()[0].corrupt, 1);
  EXPECT_EQ(source->counters()[0].received, 8);
  EXPECT_EQ(source->counters()[0].delivered, 7);
}

TEST(Capture, RepeatedTimestampsAreDroppedAndJitterStaysWithinTolerance) {
  const SimDataset d = WriteSimDataset("stamps", 3, 10);
  ConfigureSimDriver(d, "manual",
                     R"({"xtion2": {"repeat_timestamp_frames": [6]}, "xtion3": {"timestamp_jitter_us": 3000, "seed": 4}})");
  auto source = OpenDevices(d.rig, Options());
  const auto sets = Drain(*source);
  ASSERT_EQ(sets.size(), 10u);
  for (int f = 0; f < 10; ++f) {
    ExpectFrame(d, sets[f], 0, f);
    EXPECT_EQ(sets[f].present[1], f != 6) << f;
    ASSERT_TRUE(sets[f].present[2]);
    EXPECT_EQ(sets[f].frames[2].frame_index, f + 1);
    EXPECT_LE(std::abs(sets[f].frames[2].device_timestamp_us - d.timestamps_us[2][f]), 3000);
    EXPECT_TRUE(sets[f].frames[2].depth_mm == d.depth[2][f]);
    EXPECT_LE(sets[f].spread_us, 2000 + 3000);
  }
  EXPECT_EQ(source->counters()[1].duplicate, 1);
}

// The dataset frame of `sensor` stamped `t` (device clock), or -1.
int FrameAt(const SimDataset& d, int sensor, int64_t t) {
  for (int f = 0; f < d.num_frames; ++f) {
    if (d.timestamps_us[sensor][f] == t) return f;
  }
  return -1;
}

void RecordAndPlayBack(bool check_depth) {
  const SimDataset d = WriteSimDataset("record", 3, 10);
  ConfigureSimDriver(d, "manual");
  const std::string folder = testing::FreshDir("recording");
  std::vector<int64_t> recorded;
  {
    // Opened paused, the recorders are attached before the first frame, as capture records.
    SourceOptions paused = Options();
    paused.paused = true;
    auto source = OpenDevices(d.rig, paused);
    Recording recording(*source, folder);
    source->Start();
    const auto live = Drain(*source);
    ASSERT_EQ(live.size(), 10u);
    for (int f = 0; f < 10; ++f) {
      for (int s = 0; s < 3; ++s) ExpectFrame(d, live[f], s, f);  // what the reader read is exact
    }
    const RecordingInfo info = recording.Stop();
    for (const auto& s : info.sensors) {
      EXPECT_EQ(s.frames, 10) << s.name;
      recorded.push_back(s.frames);
    }
  }
  const RecordingInfo info = RecordingInfo::Load(folder);
  EXPECT_TRUE(info.complete);
  EXPECT_EQ(info.sensors[1].serial, "xtion2");
  EXPECT_EQ(info.sensors[1].file, "xtion2.oni");
  for (int s = 0; s < 3; ++s) {
    EXPECT_TRUE(InspectOniFile(folder + "/" + info.sensors[s].file).sound);
    // The device time of the file's first frame is known: the last recorded is frame 9.
    EXPECT_EQ(info.sensors[s].first_timestamp_us, d.timestamps_us[s][10 - recorded[s]]);
  }
  SourceOptions o;
  o.playback_speed = -1;  // as fast as read
  auto playback = OpenRecording(folder, o);
  const auto sets = Drain(*playback);
  ASSERT_EQ(sets.size(), static_cast<size_t>(*std::max_element(recorded.begin(), recorded.end())));
  std::vector<int> delivered(3, 0);
  for (const auto& set : sets) {
    for (int s = 0; s < 3; ++s) {
      if (!set.present[s]) continue;
      const int f = FrameAt(d, s, set.frames[s].device_timestamp_us);
      ASSERT_GE(f, 0) << "a played-back timestamp no device sent: " << set.frames[s].device_timestamp_us;
      EXPECT_EQ(f, 10 - recorded[s] + delivered[s]) << "in order";
      EXPECT_EQ(set.frames[s].timestamp_us, d.timestamps_us[s][f] + d.rig.sensors[s].time_offset_us);
      if (check_depth) ExpectFrame(d, set, s, f);
      ++delivered[s];
    }
  }
  for (int s = 0; s < 3; ++s) EXPECT_EQ(delivered[s], recorded[s]);
  EXPECT_TRUE(playback->finished());
}

// Three sensors recorded in one process and played back together: every frame, in order,
// with its device timestamp (file playback is triggered one frame a read, so no frame of a
// file is skipped however the readers' threads interleave).
TEST(Recording, RecordedOniFilesPlayBackEveryFrameWithItsTimestamp) { RecordAndPlayBack(/*check_depth=*/false); }

// The same, with every pixel of every frame: three sensors' files written at once, each
// by its own writer, play back exactly what the readers read.
TEST(Recording, RecordedOniFilesPlayBackBitForBit) { RecordAndPlayBack(/*check_depth=*/true); }

// A frame record whose fields end before its timestamp (found by fuzz_oni: the repair read
// the timestamp past the end of the file's bytes) is damage, refused by the check.
TEST(Recording, AFrameRecordTooShortForItsTimestampIsDamage) {
  auto u32 = [](std::string& b, uint32_t v) { b.append(reinterpret_cast<const char*>(&v), 4); };
  std::string bytes("NI10", 4);
  bytes += std::string("\x01\x00\x01\x00", 4);  // version 1.0.1.0: 28-byte record headers
  bytes += std::string(16, '\0');                   // max timestamp, max node id
  for (uint32_t fields : {28u, 36u}) {              // no room for timestamp and frame id, then 8 of 12 bytes
    std::string b = bytes;
    u32(b, 0x0052494E);  // "NIR"
    u32(b, 0x0A);        // new data
    u32(b, 1);           // node
    u32(b, fields);
    u32(b, 0);           // payload
    b += std::string(8, '\0');                     // undo position
    b += std::string(fields - 28, '\0');
    const std::string folder = testing::FreshDir("short_frame");
    const std::string path = folder + "/short.oni";
    std::ofstream(path, std::ios::binary) << b;
    const OniFileCheck c = InspectOniFile(path);
    EXPECT_FALSE(c.sound) << fields;
    EXPECT_EQ(c.frames, 0) << fields;
    EXPECT_NE(c.problem.find("damaged record at byte 24"), std::string::npos) << c.problem;
    EXPECT_THROW(WriteOniSoundPrefix(path, folder + "/fixed.oni"), std::runtime_error) << fields;
  }
}

// recording.json names files inside its folder and counts that make sense: a path as a
// file name (which playback, the check and --recover's repair would follow out of the
// folder), negative or wrapped counts and an impossible frame rate are refused, naming the
// field.
TEST(Recording, ARecordingJsonWithAPathOrANonsenseCountIsRefused) {
  const std::string folder = testing::FreshDir("recording_json");
  Rig rig;
  Sensor sensor;
  sensor.name = "xtion1";
  sensor.intrinsics = Intrinsics::XtionDefault();
  rig.sensors.push_back(sensor);
  rig.Save(folder + "/rig.json");
  RecordingInfo good;
  good.rig = rig;
  good.complete = true;
  good.start_time_utc = "2026-12-17T12:00:00Z";
  good.start_unix_us = 1797000000000000;
  good.sensors.push_back({"xtion1", "xtion1.oni", "sim://xtion1", "xtion1", 10, 123456});
  good.Save(folder);
  const RecordingInfo back = RecordingInfo::Load(folder);
  EXPECT_EQ(back.sensors[0].file, "xtion1.oni");
  EXPECT_EQ(back.sensors[0].frames, 10);
  EXPECT_EQ(back.start_unix_us, good.start_unix_us);
  std::ifstream in(folder + "/recording.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto refused = [&](const std::string& from, const std::string& to, const std::string& field) {
    std::string bad = text;
    const size_t at = bad.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    bad.replace(at, from.size(), to);
    { std::ofstream(folder + "/recording.json", std::ios::trunc) << bad; }
    try {
      RecordingInfo::Load(folder);
      ADD_FAILURE() << "accepted " << to;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused("\"xtion1.oni\"", "\"../outside.oni\"", "sensors[0].file");
  refused("\"xtion1.oni\"", "\"/etc/passwd\"", "sensors[0].file");
  refused("\"frames\": 10", "\"frames\": -3", "sensors[0].frames");
  refused("\"frames\": 10", "\"frames\": 18446744073709551615", "sensors[0].frames");
  refused("\"first_timestamp_us\": 123456", "\"first_timestamp_us\": -7", "first_timestamp_us");
  refused("\"frame_rate_hz\": 30.0", "\"frame_rate_hz\": 0.0", "frame_rate_hz");
  refused("\"start_unix_us\": 1797000000000000", "\"start_unix_us\": 18446744073709551615", "start_unix_us");
}

TEST(Recording, ATruncatedOrDamagedOniIsRefusedWithWhatItHolds) {
  const SimDataset d = WriteSimDataset("damaged", 1, 8);
  ConfigureSimDriver(d, "manual");
  const std::string folder = testing::FreshDir("damaged_recording");
  {
    auto source = OpenDevices(d.rig, Options());
    Recording recording(*source, folder);
    EXPECT_EQ(Drain(*source).size(), 8u);
  }
  const std::string oni = folder + "/xtion1.oni";
  std::ifstream in(oni, std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), {});
  // Cut off in the middle of the fifth frame or so (of the records: OpenNI2's recorder
  // leaves unused space after the end record).
  const std::string cut = folder + "/cut.oni";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, InspectOniFile(oni).sound_bytes * 6 / 10);
  const OniFileCheck check = InspectOniFile(cut);
  EXPECT_FALSE(check.sound);
  const int64_t whole = InspectOniFile(oni).frames;
  EXPECT_GE(check.frames, 2);
  EXPECT_LT(check.frames, whole);
  try {
    OpenOniFiles(d.rig, {cut});
    FAIL() << "a truncated file must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(cut), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(std::to_string(check.frames) + " whole frames"), std::string::npos) << e.what();
  }
  // A flipped bit in a record header is found by the walk.
  std::string flipped = bytes;
  flipped[24 + 1] ^= 0x10;  // the first record's magic
  const std::string bad = folder + "/flipped.oni";
  std::ofstream(bad, std::ios::binary) << flipped;
  EXPECT_FALSE(InspectOniFile(bad).sound);
  EXPECT_THROW(OpenOniFiles(d.rig, {bad}), std::runtime_error);
  EXPECT_THROW(CheckOniFile(folder + "/absent.oni"), std::runtime_error);
  std::ofstream(folder + "/text.oni") << "not a recording";
  EXPECT_THROW(CheckOniFile(folder + "/text.oni"), std::runtime_error);
}

TEST(DatasetSource, PlaysTheFolderThroughTheSameSynchroniser) {
  const SimDataset d = WriteSimDataset("folder", 2, 6);
  auto source = OpenDataset(d.path);
  const auto sets = Drain(*source);
  ASSERT_EQ(sets.size(), 6u);
  for (int f = 0; f < 6; ++f) {
    for (int s = 0; s < 2; ++s) ExpectFrame(d, sets[f], s, f);
  }
  EXPECT_TRUE(source->finished());
  EXPECT_THROW(OpenDataset(d.path, "absent"), std::invalid_argument);
  EXPECT_THROW(OpenDataset(d.path + "/nothing"), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::capture
