// OniWriter's files played through OpenNI2's own file player (the OniFile driver): every
// pixel, timestamp and frame number as written, from one writer and from several writing
// at once; a write failure or a cut-off file keeps its whole frames.
#include <OpenNI.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>

#include <fstream>
#include <random>
#include <thread>

#include "sim_dataset.h"
#include "voxmocap/capture/oni_writer.h"
#include "voxmocap/capture/openni_source.h"
#include "voxmocap/capture/recording.h"

namespace voxmocap::capture {
namespace {

struct TestFrame {
  int64_t timestamp_us;
  std::vector<uint16_t> depth;
};

// Seeded frames that take every path of the codec: zero (no depth), values at and near
// the stream's maximum and the 16-bit maximum, smooth slopes (small steps), runs of one
// value (zero steps), noise (large steps, whole indices), odd-length runs at the end.
std::vector<TestFrame> MakeFrames(int width, int height, int count, int max_depth, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> any(0, max_depth);
  std::uniform_int_distribution<int> kind(0, 9);
  const int specials[] = {0, 1, max_depth - 1, max_depth, 0xFFFF, 0xFFFE};
  std::vector<TestFrame> frames;
  int64_t t = 1'234'567'890 + seed;
  for (int f = 0; f < count; ++f) {
    TestFrame frame;
    t += 33'000 + static_cast<int>(rng() % 700);  // uneven spacing, as a device's clock
    frame.timestamp_us = t;
    frame.depth.resize(static_cast<size_t>(width) * height);
    const int base = any(rng);
    for (int i = 0; i < width * height; ++i) {
      const int x = i % width, y = i / width;
      uint16_t v;
      const int k = kind(rng);
      if (f == 0) {
        v = static_cast<uint16_t>(any(rng));  // pure noise: thousands of distinct values
      } else if (y < height / 4) {
        v = 0;  // a band of no depth
      } else if (k == 0) {
        v = static_cast<uint16_t>(specials[rng() % 6]);
      } else if (k == 1) {
        v = static_cast<uint16_t>(any(rng));
      } else {
        v = static_cast<uint16_t>(std::min(max_depth, base / 2 + x / 3 + y % 40));
      }
      frame.depth[i] = v;
    }
    // A last frame of one value but for its final pixel (zero runs, then a lone nibble).
    if (f == count - 1) {
      std::fill(frame.depth.begin(), frame.depth.end(), static_cast<uint16_t>(max_depth));
      frame.depth.back() = static_cast<uint16_t>(max_depth - 3);
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

OniDepthStream Stream(int width, int height) {
  OniDepthStream s;
  s.width = width;
  s.height = height;
  s.fps = 30;
  s.max_depth = 10000;
  s.horizontal_fov_rad = 1.0226f;
  s.vertical_fov_rad = 0.7966f;
  return s;
}

// Plays `path` through OpenNI2's player one frame a read and checks each frame against
// `frames`: pixels, time from the first frame, frame number, video mode.
void ExpectPlaysBack(const std::string& path, const OniDepthStream& s, const std::vector<TestFrame>& frames) {
  OpenNISession session;
  openni::Device device;
  ASSERT_EQ(device.open(path.c_str()), openni::STATUS_OK) << path << ": " << openni::OpenNI::getExtendedError();
  ASSERT_EQ(device.setProperty(ONI_DEVICE_PROPERTY_PLAYBACK_SPEED, -1.0f), openni::STATUS_OK);
  // With repeat on, the player waits for the next read at the file's end instead of
  // spinning there: its loop walks its stream list unlocked, and a stream destroyed
  // meanwhile crashed it (OpenNI2's PlayerDevice::MainLoop).
  device.getPlaybackControl()->setRepeatEnabled(true);
  openni::VideoStream stream;
  ASSERT_EQ(stream.create(device, openni::SENSOR_DEPTH), openni::STATUS_OK);
  EXPECT_EQ(stream.getMaxPixelValue(), s.max_depth);
  EXPECT_FLOAT_EQ(stream.getHorizontalFieldOfView(), s.horizontal_fov_rad);
  EXPECT_FLOAT_EQ(stream.getVerticalFieldOfView(), s.vertical_fov_rad);
  int n = 0;
  ASSERT_EQ(stream.getProperty(ONI_STREAM_PROPERTY_NUMBER_OF_FRAMES, &n), openni::STATUS_OK);
  EXPECT_EQ(n, static_cast<int>(frames.size()));
  ASSERT_EQ(stream.start(), openni::STATUS_OK);
  openni::VideoStream* streams[] = {&stream};
  for (size_t f = 0; f < frames.size(); ++f) {
    int ready = -1;
    ASSERT_EQ(openni::OpenNI::waitForAnyStream(streams, 1, &ready, 5000), openni::STATUS_OK) << path << " frame " << f;
    openni::VideoFrameRef frame;
    ASSERT_EQ(stream.readFrame(&frame), openni::STATUS_OK);
    EXPECT_EQ(frame.getFrameIndex(), static_cast<int>(f + 1));
    EXPECT_EQ(static_cast<int64_t>(frame.getTimestamp()), frames[f].timestamp_us - frames[0].timestamp_us)
        << path << " frame " << f;
    EXPECT_EQ(frame.getVideoMode().getPixelFormat(), openni::PIXEL_FORMAT_DEPTH_1_MM);
    EXPECT_EQ(frame.getVideoMode().getFps(), s.fps);
    ASSERT_EQ(frame.getWidth(), s.width);
    ASSERT_EQ(frame.getHeight(), s.height);
    ASSERT_EQ(frame.getDataSize(), static_cast<int>(frames[f].depth.size() * sizeof(uint16_t)));
    const auto* px = static_cast<const uint16_t*>(frame.getData());
    int differ = 0, first = -1;
    for (size_t i = 0; i < frames[f].depth.size(); ++i) {
      if (px[i] != frames[f].depth[i]) {
        if (first < 0) first = static_cast<int>(i);
        ++differ;
      }
    }
    EXPECT_EQ(differ, 0) << path << " frame " << f << " differs in " << differ << " pixels, first at " << first
                         << " (" << (first >= 0 ? px[first] : 0) << " for "
                         << (first >= 0 ? frames[f].depth[first] : 0) << ")";
  }
  stream.stop();
  stream.destroy();
  device.close();
}

std::string Bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), {});
}

TEST(OniWriter, FramesPlayBackThroughOpenNI2BitForBitWithTheirTimestamps) {
  const std::string dir = testing::FreshDir("oni_writer");
  const OniDepthStream s = Stream(640, 480);
  const auto frames = MakeFrames(640, 480, 6, s.max_depth, 7);
  const std::string path = dir + "/one.oni";
  {
    OniWriter writer(path, s);
    for (const auto& f : frames) writer.Write(f.timestamp_us, f.depth.data());
    writer.Close();
    EXPECT_EQ(writer.frames(), 6);
    EXPECT_EQ(writer.first_timestamp_us(), frames[0].timestamp_us);
  }
  const OniFileCheck c = InspectOniFile(path);
  EXPECT_TRUE(c.sound) << c.problem;
  EXPECT_EQ(c.frames, 6);
  EXPECT_EQ(c.sound_bytes, c.file_bytes);
  ExpectPlaysBack(path, s, frames);
}

TEST(OniWriter, AnOddSizedStreamPlaysBackBitForBit) {
  const std::string dir = testing::FreshDir("oni_writer_odd");
  const OniDepthStream s = Stream(33, 17);
  const auto frames = MakeFrames(33, 17, 5, s.max_depth, 11);
  const std::string path = dir + "/odd.oni";
  {
    OniWriter writer(path, s);
    for (const auto& f : frames) writer.Write(f.timestamp_us, f.depth.data());
  }  // closed by its destructor
  EXPECT_TRUE(InspectOniFile(path).sound);
  ExpectPlaysBack(path, s, frames);
}

TEST(OniWriter, WritersOnSeveralThreadsAtOnceWriteExactFiles) {
  const std::string dir = testing::FreshDir("oni_writer_threads");
  const OniDepthStream s = Stream(640, 480);
  constexpr int kWriters = 4, kFrames = 12;
  std::vector<std::vector<TestFrame>> frames;
  for (int w = 0; w < kWriters; ++w) frames.push_back(MakeFrames(640, 480, kFrames, s.max_depth, 100 + w));
  std::vector<std::thread> threads;
  std::vector<QueuedOniWriter::Result> results(kWriters);
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      // Half write in place, half through the queue, all at the same time.
      const std::string path = dir + "/w" + std::to_string(w) + ".oni";
      if (w % 2 == 0) {
        OniWriter writer(path, s);
        for (const auto& f : frames[w]) writer.Write(f.timestamp_us, f.depth.data());
        writer.Close();
        results[w].frames = writer.frames();
      } else {
        QueuedOniWriter writer(path, s, /*max_queued=*/kFrames);
        for (const auto& f : frames[w]) EXPECT_TRUE(writer.Push(f.timestamp_us, f.depth.data()));
        results[w] = writer.Close();
        EXPECT_EQ(results[w].first_timestamp_us, frames[w][0].timestamp_us);
      }
    });
  }
  for (auto& t : threads) t.join();
  for (int w = 0; w < kWriters; ++w) {
    EXPECT_EQ(results[w].frames, kFrames);
    EXPECT_EQ(results[w].dropped, 0);
    EXPECT_EQ(results[w].error, "");
    ExpectPlaysBack(dir + "/w" + std::to_string(w) + ".oni", s, frames[w]);
  }
}

TEST(OniWriter, AFileCutOffWhileWritingIsRecoveredWithItsWholeFrames) {
  const std::string dir = testing::FreshDir("oni_writer_cut");
  const OniDepthStream s = Stream(640, 480);
  const auto frames = MakeFrames(640, 480, 5, s.max_depth, 21);
  const std::string path = dir + "/open.oni", killed = dir + "/killed.oni";
  OniWriter writer(path, s);
  for (const auto& f : frames) writer.Write(f.timestamp_us, f.depth.data());
  // What a process killed now leaves: the records written so far, not closed.
  const std::string bytes = Bytes(path);
  std::ofstream(killed, std::ios::binary) << bytes;
  const OniFileCheck c = InspectOniFile(killed);
  EXPECT_FALSE(c.sound);
  EXPECT_EQ(c.frames, 5);
  EXPECT_EQ(c.sound_bytes, c.file_bytes);
  // Cut inside the last frame as well.
  const std::string cut = dir + "/cut.oni";
  std::ofstream(cut, std::ios::binary) << bytes.substr(0, bytes.size() - 1000);
  EXPECT_EQ(InspectOniFile(cut).frames, 4);
  const std::string recovered = dir + "/recovered.oni";
  EXPECT_EQ(WriteOniSoundPrefix(killed, recovered), 5);
  EXPECT_TRUE(InspectOniFile(recovered).sound);
  ExpectPlaysBack(recovered, s, frames);
  EXPECT_EQ(WriteOniSoundPrefix(cut, recovered), 4);
  ExpectPlaysBack(recovered, s, std::vector<TestFrame>(frames.begin(), frames.begin() + 4));
  writer.Close();
  ExpectPlaysBack(path, s, frames);
}

TEST(OniWriter, AWriteFailureIsReportedAndKeepsTheWholeFrames) {
  const std::string dir = testing::FreshDir("oni_writer_full");
  const OniDepthStream s = Stream(640, 480);
  const auto frames = MakeFrames(640, 480, 6, s.max_depth, 31);
  const std::string path = dir + "/full.oni";
  // The file may grow to the size of the header and three frames and a half: the disk
  // fills up (EFBIG here; SIGXFSZ ignored so that write() reports it).
  int64_t limit = 0;
  {
    const std::string probe = dir + "/probe.oni";
    OniWriter writer(probe, s);
    for (int f = 0; f < 4; ++f) {
      writer.Write(frames[f].timestamp_us, frames[f].depth.data());
      if (f == 2) limit = writer.bytes();
    }
    limit = (limit + writer.bytes()) / 2;
  }
  struct sigaction ignore {}, old {};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGXFSZ, &ignore, &old);
  rlimit saved{};
  getrlimit(RLIMIT_FSIZE, &saved);
  rlimit small = saved;
  small.rlim_cur = static_cast<rlim_t>(limit);
  setrlimit(RLIMIT_FSIZE, &small);
  std::string error;
  int written = 0;
  {
    OniWriter writer(path, s);
    try {
      for (const auto& f : frames) {
        writer.Write(f.timestamp_us, f.depth.data());
        ++written;
      }
    } catch (const std::runtime_error& e) {
      error = e.what();
    }
    EXPECT_TRUE(writer.failed());
    EXPECT_THROW(writer.Write(frames[5].timestamp_us, frames[5].depth.data()), std::runtime_error);
    EXPECT_THROW(writer.Close(), std::runtime_error);
  }
  // The queued writer reports it through Push and Close.
  QueuedOniWriter::Result queued;
  std::vector<std::string> problems;
  {
    QueuedOniWriter writer(dir + "/queued.oni", s, 16);
    for (size_t f = 0; f < frames.size(); ++f) {
      // Time for the writer thread to meet the failure before the last frame comes.
      std::this_thread::sleep_for(std::chrono::milliseconds(f + 1 == frames.size() ? 500 : 20));
      std::string problem;
      writer.Push(frames[f].timestamp_us, frames[f].depth.data(), &problem);
      if (!problem.empty()) problems.push_back(problem);
    }
    queued = writer.Close();
  }
  setrlimit(RLIMIT_FSIZE, &saved);
  sigaction(SIGXFSZ, &old, nullptr);
  EXPECT_EQ(written, 3);
  EXPECT_NE(error.find(path), std::string::npos) << error;
  EXPECT_NE(error.find("3 whole frames kept"), std::string::npos) << error;
  const OniFileCheck c = InspectOniFile(path);
  EXPECT_FALSE(c.sound);
  EXPECT_EQ(c.frames, 3);
  EXPECT_EQ(c.sound_bytes, c.file_bytes);  // cut back to its whole records
  const std::string recovered = dir + "/recovered.oni";
  EXPECT_EQ(WriteOniSoundPrefix(path, recovered), 3);
  ExpectPlaysBack(recovered, s, std::vector<TestFrame>(frames.begin(), frames.begin() + 3));
  EXPECT_EQ(queued.frames, 3);
  EXPECT_EQ(queued.dropped, 3);
  EXPECT_NE(queued.error.find("cannot write a frame"), std::string::npos) << queued.error;
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("recording stopped"), std::string::npos) << problems[0];
  // A file that cannot be created is refused, naming it.
  EXPECT_THROW(OniWriter(dir + "/absent/x.oni", s), std::runtime_error);
  EXPECT_THROW(OniWriter(dir + "/big.oni", Stream(4000, 3000)), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::capture
