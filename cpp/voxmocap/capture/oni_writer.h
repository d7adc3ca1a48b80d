// An .oni writer of our own for one depth stream, in the layout OpenNI2's recorder writes
// and its file player (the OniFile driver) reads, depth compressed with the player's
// "16zT" codec (16z with an embedded value table).
//
// OpenNI2's own recorder compresses depth with a function-level static table, shared by
// every recorder of a process, so two recording at once corrupt each other's frames. This
// writer keeps all its state in the object: writers on different threads share nothing.
//
// File layout (little-endian; see InspectOniFile in recording.h for the record header):
//   header "NI10", version 1.0.1.0, max timestamp (all ones), max node id (1)
//   node added (node 1 "Depth", codec 16zT, frames, min/max timestamp, seek table position)
//   the stream's properties (frame size, max depth, video mode, pixel format, FOV, ...)
//   node state ready, node data begin
//   one new-data record a frame (file time in us from the first frame, frame number from 1)
//   on Close: node removed, seek table, end; the node-added record gets the frame count,
//   last timestamp and seek table position.
// A file cut off before Close (process killed, disk full) is a sound prefix of whole
// records up to its last whole frame, which WriteOniSoundPrefix closes.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace voxmocap::capture {

// What the player is told about the stream (PIXEL_FORMAT_DEPTH_1_MM).
struct OniDepthStream {
  int width = 640;
  int height = 480;
  int fps = 30;
  int max_depth = 10000;  // the stream's maximum value (OpenNI2's ONI_STREAM_PROPERTY_MAX_VALUE)
  float horizontal_fov_rad = 1.0226f;
  float vertical_fov_rad = 0.796616f;
  bool mirrored = false;
};

namespace oni_detail {

// The 16zT depth codec's encoder (the decoder is OpenNI2's XnStreamUncompressDepth16ZWithEmbTable):
//   u16 table size N, N u16 values (the distinct depths, ascending), u16 index of pixel 0,
//   then each next pixel's index as a step from the previous one:
//     a nibble 6 - step for steps of -6..6, two a byte (high nibble first);
//     0xE1..0xEF: 1..15 pairs of zero steps;
//     nibble or byte 0xF then one byte 192 - step for steps of -63..63 (byte 0xFF when no
//     nibble is pending), or two bytes: the index itself, big-endian (below 0x8000);
//     a lone last nibble is closed by a low nibble 0xD.
// The value table is rebuilt for each frame in the encoder's own buffers.
class DepthEncoder16zT {
 public:
  // At most this many distinct values a frame: an index written whole has 15 bits.
  static constexpr size_t kMaxDistinctValues = 0x8000;
  // Appends the encoded frame to `out`; std::invalid_argument for a frame with more than
  // kMaxDistinctValues distinct values (never a depth frame in millimetres).
  void Encode(const uint16_t* pixels, size_t count, std::vector<uint8_t>* out);

 private:
  std::vector<uint16_t> index_of_;  // value -> table index (valid for values present)
  std::vector<uint8_t> present_;
};

}  // namespace oni_detail

// Writes one depth stream to an .oni file. Not thread-safe itself (one writer, one thread),
// but writers share nothing with each other.
class OniWriter {
 public:
  // Creates (or truncates) `path` and writes the header and the stream's records. Throws
  // std::runtime_error naming the file when it cannot be written, std::invalid_argument
  // for a stream the player cannot hold.
  OniWriter(const std::string& path, const OniDepthStream& stream);
  // Closes the file (errors are lost: call Close() to see them).
  ~OniWriter();
  OniWriter(const OniWriter&) = delete;
  OniWriter& operator=(const OniWriter&) = delete;

  // Appends one frame of width * height pixels stamped `device_timestamp_us`; the file
  // stores times from its first frame. On a write failure (a full disk) throws
  // std::runtime_error naming the file; the file is cut back to its whole frames and no
  // more frames are taken.
  void Write(int64_t device_timestamp_us, const uint16_t* depth);

  // Writes the seek table and the end record and completes the node record; idempotent.
  // Throws std::runtime_error on a write failure, leaving the whole frames (recoverable).
  void Close();

  const std::string& path() const { return path_; }
  int64_t frames() const { return frames_; }
  // -1 before the first frame.
  int64_t first_timestamp_us() const { return first_timestamp_us_; }
  // Bytes written (the file's length).
  int64_t bytes() const { return end_; }
  bool failed() const { return failed_; }

 private:
  struct SeekEntry {
    uint64_t timestamp;
    uint64_t position;
  };
  // Writes `bytes` at the end; on failure cuts the file back and throws.
  void Append(const std::vector<uint8_t>& bytes, const char* what);
  void PatchAt(uint64_t offset, const std::vector<uint8_t>& bytes, const char* what);
  [[noreturn]] void Fail(const std::string& what, int error);

  std::string path_;
  OniDepthStream stream_;
  int fd_ = -1;
  bool closed_ = false;
  bool failed_ = false;
  int64_t end_ = 0;         // bytes written and kept
  int64_t frames_ = 0;
  int64_t first_timestamp_us_ = -1;
  uint64_t last_file_time_ = 0;
  uint64_t last_data_record_ = 0;  // position of the last new-data record (its undo link)
  std::vector<SeekEntry> seek_table_;
  oni_detail::DepthEncoder16zT encoder_;
  std::vector<uint8_t> record_;  // the record being assembled
};

// An OniWriter on a thread of its own behind a bounded queue, for a reader thread that
// must not wait on the disk: Push copies the frame and returns at once.
class QueuedOniWriter {
 public:
  struct Result {
    int64_t frames = 0;
    int64_t first_timestamp_us = -1;
    int64_t dropped = 0;  // frames not taken: the queue was full or the writer had failed
    std::string error;    // the first write failure, empty when none
  };

  // Throws as OniWriter's constructor.
  QueuedOniWriter(const std::string& path, const OniDepthStream& stream, size_t max_queued = 64);
  ~QueuedOniWriter();  // Close(), its result lost
  QueuedOniWriter(const QueuedOniWriter&) = delete;
  QueuedOniWriter& operator=(const QueuedOniWriter&) = delete;

  // Queues a copy of width * height pixels. False when the frame is not recorded; then
  // `problem` says why the first time each reason occurs (else it is left empty).
  bool Push(int64_t device_timestamp_us, const uint16_t* depth, std::string* problem = nullptr);

  // Writes what is queued, closes the file and joins the thread; idempotent.
  Result Close();

 private:
  struct Item {
    int64_t timestamp_us;
    std::vector<uint16_t> depth;
  };
  void Loop();

  OniWriter writer_;
  const size_t pixels_;
  const size_t max_queued_;
  std::mutex close_mutex_;  // one Close at a time
  std::mutex mutex_;
  std::condition_variable cv_;
  std::deque<Item> queue_;
  std::vector<std::vector<uint16_t>> spare_;  // buffers written, for reuse
  bool closing_ = false;
  bool closed_ = false;
  bool reported_full_ = false;
  bool reported_error_ = false;
  Result result_;
  std::thread thread_;
};

}  // namespace voxmocap::capture
