#include "voxmocap/capture/oni_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <limits>
#include <stdexcept>

namespace voxmocap::capture {

namespace {

// Record types and the header fields, as OpenNI2's file player reads them
// (Source/Drivers/OniFile/DataRecords.h).
constexpr uint32_t kRecordMagic = 0x0052494E;  // "NIR\0"
constexpr uint32_t kRecordIntProperty = 0x03;
constexpr uint32_t kRecordGeneralProperty = 0x06;
constexpr uint32_t kRecordNodeRemoved = 0x07;
constexpr uint32_t kRecordNodeDataBegin = 0x08;
constexpr uint32_t kRecordNodeStateReady = 0x09;
constexpr uint32_t kRecordNewData = 0x0A;
constexpr uint32_t kRecordEnd = 0x0B;
constexpr uint32_t kRecordNodeAdded = 0x0D;
constexpr uint32_t kRecordSeekTable = 0x0E;
constexpr size_t kRecordHeaderBytes = 28;  // magic, type, node, fields size, payload size, u64 undo
constexpr size_t kFileHeaderBytes = 24;
// The one stream of the file; the player sizes its node table by the header's max node id.
constexpr uint32_t kNodeId = 1;
constexpr uint32_t kNodeTypeDepth = 2;
constexpr uint32_t kCodec16zEmbTables = '1' | ('6' << 8) | ('z' << 16) | (static_cast<uint32_t>('T') << 24);
// OpenNI 1 pixel format "grayscale 16 bit" (what OpenNI2's recorder writes for depth) and
// its bit in the supported-formats bit field; OpenNI2's ONI_PIXEL_FORMAT_DEPTH_1_MM.
constexpr uint64_t kXnPixelFormatGray16 = 4;
constexpr uint32_t kXnSupportedGray16Bit = 1u << 3;
constexpr uint64_t kOniPixelFormatDepth1mm = 100;
// Fields "unknown yet" while recording (the player then trusts every frame number).
constexpr uint32_t kUnknownFrames = 0xFFFFFFFF;
constexpr uint64_t kUnknownTimestamp = std::numeric_limits<uint64_t>::max();
// The player decodes a frame into a buffer of this size (PlayerNode::DATA_MAX_SIZE).
constexpr size_t kPlayerMaxFrameBytes = 1600 * 1200 * 3;

void Put(std::vector<uint8_t>* out, const void* data, size_t n) {
  const auto* p = static_cast<const uint8_t*>(data);
  out->insert(out->end(), p, p + n);
}
void Put16(std::vector<uint8_t>* out, uint16_t v) { Put(out, &v, sizeof(v)); }
void Put32(std::vector<uint8_t>* out, uint32_t v) { Put(out, &v, sizeof(v)); }
void Put64(std::vector<uint8_t>* out, uint64_t v) { Put(out, &v, sizeof(v)); }
void PutDouble(std::vector<uint8_t>* out, double v) { Put(out, &v, sizeof(v)); }
void Set32(std::vector<uint8_t>* out, size_t at, uint32_t v) { std::memcpy(out->data() + at, &v, sizeof(v)); }

// Assembles one record in `out` (cleared): the header, then fields, then the payload.
class RecordBuilder {
 public:
  RecordBuilder(std::vector<uint8_t>* out, uint32_t type, uint32_t node, uint64_t undo) : out_(out) {
    out_->clear();
    Put32(out_, kRecordMagic);
    Put32(out_, type);
    Put32(out_, node);
    Put32(out_, 0);  // fields size (the header's too), set by Payload()
    Put32(out_, 0);  // payload size, set by Done()
    Put64(out_, undo);
  }
  // A string field: its size with the terminating NUL, then its bytes and the NUL.
  void String(const char* s) {
    const size_t n = std::strlen(s) + 1;
    Put32(out_, static_cast<uint32_t>(n));
    Put(out_, s, n);
  }
  std::vector<uint8_t>* out() { return out_; }
  // Ends the fields; what is appended next is the payload.
  void Payload() {
    fields_end_ = out_->size();
    Set32(out_, 12, static_cast<uint32_t>(fields_end_));
  }
  std::vector<uint8_t>& Done() {
    if (fields_end_ == 0) Payload();
    Set32(out_, 16, static_cast<uint32_t>(out_->size() - fields_end_));
    return *out_;
  }

 private:
  std::vector<uint8_t>* out_;
  size_t fields_end_ = 0;
};

std::vector<uint8_t>& NodeAddedRecord(std::vector<uint8_t>* out, uint32_t frames, uint64_t max_timestamp,
                                      uint64_t seek_table) {
  RecordBuilder r(out, kRecordNodeAdded, kNodeId, 0);
  r.String("Depth");
  Put32(out, kNodeTypeDepth);
  Put32(out, kCodec16zEmbTables);
  Put32(out, frames);
  Put64(out, 0);  // min timestamp
  Put64(out, max_timestamp);
  Put64(out, seek_table);
  return r.Done();
}

std::vector<uint8_t>& GeneralProperty(std::vector<uint8_t>* out, const char* name, const void* data, size_t n) {
  RecordBuilder r(out, kRecordGeneralProperty, kNodeId, 0);
  r.String(name);
  Put32(out, static_cast<uint32_t>(n));
  Put(out, data, n);
  return r.Done();
}

std::vector<uint8_t>& IntProperty(std::vector<uint8_t>* out, const char* name, uint64_t value) {
  GeneralProperty(out, name, &value, sizeof(value));
  Set32(out, 4, kRecordIntProperty);
  return *out;
}

std::vector<uint8_t>& EmptyRecord(std::vector<uint8_t>* out, uint32_t type, uint32_t node, uint64_t undo = 0) {
  RecordBuilder r(out, type, node, undo);
  return r.Done();
}

}  // namespace

namespace oni_detail {

void DepthEncoder16zT::Encode(const uint16_t* pixels, size_t count, std::vector<uint8_t>* out) {
  if (count == 0) throw std::invalid_argument("16zT: an empty frame");
  constexpr size_t kValues = 0x10000;
  present_.assign(kValues, 0);
  index_of_.resize(kValues);
  for (size_t i = 0; i < count; ++i) present_[pixels[i]] = 1;
  const size_t start = out->size();
  Put16(out, 0);  // the table size, known below
  uint32_t distinct = 0;
  for (uint32_t v = 0; v < kValues; ++v) {
    if (!present_[v]) continue;
    if (distinct == kMaxDistinctValues) {
      out->resize(start);
      throw std::invalid_argument("16zT: a frame of more than " + std::to_string(kMaxDistinctValues) +
                                  " distinct depth values");
    }
    index_of_[v] = static_cast<uint16_t>(distinct++);
    Put16(out, static_cast<uint16_t>(v));
  }
  const uint16_t table_size = static_cast<uint16_t>(distinct);
  std::memcpy(out->data() + start, &table_size, sizeof(table_size));

  int prev = index_of_[pixels[0]];
  Put16(out, static_cast<uint16_t>(prev));
  int pending = -1;    // the first nibble of a byte not yet complete
  int zero_pairs = 0;  // whole bytes of two zero steps not yet written
  auto flush_zeros = [&] {
    if (zero_pairs > 0) out->push_back(static_cast<uint8_t>(0xE0 + zero_pairs));
    zero_pairs = 0;
  };
  for (size_t i = 1; i < count; ++i) {
    const int cur = index_of_[pixels[i]];
    const int step = cur - prev;
    prev = cur;
    if (step >= -6 && step <= 6) {
      const int nibble = 6 - step;
      if (pending < 0) {
        pending = nibble;
        continue;
      }
      const int byte = (pending << 4) | nibble;
      pending = -1;
      if (byte == 0x66) {
        if (++zero_pairs == 15) flush_zeros();
      } else {
        flush_zeros();
        out->push_back(static_cast<uint8_t>(byte));
      }
      continue;
    }
    // Pixels before this one first: the zero pairs, then a pending nibble with the escape.
    flush_zeros();
    out->push_back(pending < 0 ? 0xFF : static_cast<uint8_t>((pending << 4) | 0x0F));
    pending = -1;
    if (step >= -63 && step <= 63) {
      out->push_back(static_cast<uint8_t>(192 - step));
    } else {
      out->push_back(static_cast<uint8_t>(cur >> 8));  // below 0x80: told apart from a step
      out->push_back(static_cast<uint8_t>(cur & 0xFF));
    }
  }
  flush_zeros();
  if (pending >= 0) out->push_back(static_cast<uint8_t>((pending << 4) | 0x0D));
}

}  // namespace oni_detail

OniWriter::OniWriter(const std::string& path, const OniDepthStream& stream) : path_(path), stream_(stream) {
  const int64_t frame_bytes = int64_t{2} * stream.width * stream.height;
  if (stream.width <= 0 || stream.height <= 0 || frame_bytes > static_cast<int64_t>(kPlayerMaxFrameBytes)) {
    throw std::invalid_argument(path + ": a depth stream of " + std::to_string(stream.width) + "x" +
                                std::to_string(stream.height) + " (OpenNI2's player holds frames up to " +
                                std::to_string(kPlayerMaxFrameBytes) + " bytes)");
  }
  if (stream.fps <= 0 || stream.max_depth <= 0 || stream.max_depth > 0xFFFF) {
    throw std::invalid_argument(path + ": bad depth stream (fps " + std::to_string(stream.fps) + ", max depth " +
                                std::to_string(stream.max_depth) + ")");
  }
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(path + ": cannot create: " + std::strerror(errno));

  // Everything before the first frame is written at once: a file is either empty or has
  // its whole stream description.
  std::vector<uint8_t> head;
  Put(&head, "NI10", 4);
  head.push_back(1);  // version 1.0.1.0: 64-bit positions in records
  head.push_back(0);
  Put16(&head, 1);
  Put32(&head, 0);
  Put64(&head, kUnknownTimestamp);  // the player refuses frames stamped past this
  Put32(&head, kNodeId);            // the highest node id
  auto add = [&](const std::vector<uint8_t>& record) { head.insert(head.end(), record.begin(), record.end()); };
  add(NodeAddedRecord(&record_, kUnknownFrames, kUnknownTimestamp, 0));
  add(IntProperty(&record_, "oniRequiredFrameSize", static_cast<uint64_t>(frame_bytes)));
  add(IntProperty(&record_, "xnIsGenerating", 1));
  // The player's 16zT decoder is created only once it knows the stream's max value.
  add(IntProperty(&record_, "xnDeviceMaxDepth", static_cast<uint64_t>(stream.max_depth)));
  const uint32_t mode[] = {static_cast<uint32_t>(stream.width), static_cast<uint32_t>(stream.height),
                           static_cast<uint32_t>(stream.fps)};
  add(IntProperty(&record_, "xnSupportedMapOutputModesCount", 1));
  add(GeneralProperty(&record_, "xnSupportedMapOutputModes", mode, sizeof(mode)));
  add(GeneralProperty(&record_, "xnMapOutputMode", mode, sizeof(mode)));
  add(GeneralProperty(&record_, "xnSupportedPixelFormats", &kXnSupportedGray16Bit, sizeof(kXnSupportedGray16Bit)));
  add(IntProperty(&record_, "xnPixelFormat", kXnPixelFormatGray16));
  add(IntProperty(&record_, "oniPixelFormat", kOniPixelFormatDepth1mm));
  std::vector<uint8_t> fov;
  PutDouble(&fov, stream.horizontal_fov_rad);
  PutDouble(&fov, stream.vertical_fov_rad);
  add(GeneralProperty(&record_, "xnFOV", fov.data(), fov.size()));
  // The player's frames need a cropping property (here: off).
  add(IntProperty(&record_, "Cropping", 1));
  std::vector<uint8_t> cropping;
  Put32(&cropping, 0);  // enabled
  for (int i = 0; i < 4; ++i) Put16(&cropping, 0);  // x, y, width, height
  add(GeneralProperty(&record_, "xnCropping", cropping.data(), cropping.size()));
  add(IntProperty(&record_, "Mirror", 1));
  add(IntProperty(&record_, "xnMirror", stream.mirrored ? 1 : 0));
  add(EmptyRecord(&record_, kRecordNodeStateReady, kNodeId));
  {
    RecordBuilder r(&record_, kRecordNodeDataBegin, kNodeId, 0);
    Put32(&record_, kUnknownFrames);
    Put64(&record_, kUnknownTimestamp);
    add(r.Done());
  }
  try {
    Append(head, "cannot write the file header");
  } catch (...) {
    ::close(fd_);
    fd_ = -1;
    throw;
  }
}

OniWriter::~OniWriter() {
  try {
    Close();
  } catch (const std::exception&) {
    // Close() called explicitly reports it; the whole frames stay in the file.
  }
  if (fd_ >= 0) ::close(fd_);
}

void OniWriter::Fail(const std::string& what, int error) {
  failed_ = true;
  // Cut back to the records written whole, so that the file stays a sound prefix.
  if (::ftruncate(fd_, end_) == 0) ::lseek(fd_, end_, SEEK_SET);
  throw std::runtime_error(path_ + ": " + what + ": " + std::strerror(error) + " (" + std::to_string(frames_) +
                           " whole frames kept)");
}

void OniWriter::Append(const std::vector<uint8_t>& bytes, const char* what) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) Fail(what, n < 0 ? errno : ENOSPC);
    done += static_cast<size_t>(n);
  }
  end_ += static_cast<int64_t>(bytes.size());
}

void OniWriter::PatchAt(uint64_t offset, const std::vector<uint8_t>& bytes, const char* what) {
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      failed_ = true;
      throw std::runtime_error(path_ + ": " + what + ": " + std::strerror(n < 0 ? errno : ENOSPC));
    }
    done += static_cast<size_t>(n);
  }
}

void OniWriter::Write(int64_t device_timestamp_us, const uint16_t* depth) {
  if (closed_) throw std::logic_error(path_ + ": written after Close()");
  if (failed_) throw std::runtime_error(path_ + ": an earlier write failed; no more frames are written");
  if (frames_ + 1 >= kUnknownFrames) throw std::runtime_error(path_ + ": too many frames for one .oni file");
  const int64_t first = first_timestamp_us_ < 0 ? device_timestamp_us : first_timestamp_us_;
  // Times from the first frame, modulo 2^64 as OpenNI2's recorder keeps them.
  const uint64_t file_time = static_cast<uint64_t>(device_timestamp_us) - static_cast<uint64_t>(first);
  const uint64_t position = static_cast<uint64_t>(end_);
  RecordBuilder r(&record_, kRecordNewData, kNodeId, last_data_record_);
  Put64(&record_, file_time);
  Put32(&record_, static_cast<uint32_t>(frames_ + 1));  // frame numbers start at 1
  r.Payload();
  encoder_.Encode(depth, static_cast<size_t>(stream_.width) * stream_.height, &record_);
  Append(r.Done(), "cannot write a frame");
  ++frames_;
  first_timestamp_us_ = first;
  last_file_time_ = file_time;
  last_data_record_ = position;
  seek_table_.push_back({file_time, position});
}

void OniWriter::Close() {
  if (closed_ || fd_ < 0) return;
  closed_ = true;
  if (failed_) {
    throw std::runtime_error(path_ + ": not completed after a write failure (" + std::to_string(frames_) +
                             " whole frames kept, recoverable)");
  }
  const uint64_t node_removed = static_cast<uint64_t>(end_);
  std::vector<uint8_t> tail = EmptyRecord(&record_, kRecordNodeRemoved, kNodeId, kFileHeaderBytes);
  const uint64_t seek_table = node_removed + tail.size();
  {
    // One entry a frame after an empty one for frame 0: timestamp, configuration id, position.
    RecordBuilder r(&record_, kRecordSeekTable, kNodeId, 0);
    r.Payload();
    const uint8_t empty[20] = {};
    Put(&record_, empty, sizeof(empty));
    for (const SeekEntry& e : seek_table_) {
      Put64(&record_, e.timestamp);
      Put32(&record_, 0);
      Put64(&record_, e.position);
    }
    const auto& rec = r.Done();
    tail.insert(tail.end(), rec.begin(), rec.end());
  }
  const auto& end = EmptyRecord(&record_, kRecordEnd, 0);
  tail.insert(tail.end(), end.begin(), end.end());
  Append(tail, "cannot write the seek table and end record");
  PatchAt(kFileHeaderBytes,
          NodeAddedRecord(&record_, static_cast<uint32_t>(frames_), last_file_time_, seek_table),
          "cannot complete the node record");
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) throw std::runtime_error(path_ + ": close failed: " + std::strerror(errno));
}

QueuedOniWriter::QueuedOniWriter(const std::string& path, const OniDepthStream& stream, size_t max_queued)
    : writer_(path, stream),
      pixels_(static_cast<size_t>(stream.width) * stream.height),
      max_queued_(max_queued == 0 ? 1 : max_queued) {
  thread_ = std::thread([this] { Loop(); });
}

QueuedOniWriter::~QueuedOniWriter() { Close(); }

bool QueuedOniWriter::Push(int64_t device_timestamp_us, const uint16_t* depth, std::string* problem) {
  std::vector<uint16_t> buffer;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (closing_) return false;
    if (!result_.error.empty() || queue_.size() >= max_queued_) {
      ++result_.dropped;
      bool& reported = result_.error.empty() ? reported_full_ : reported_error_;
      if (problem != nullptr && !reported) {
        *problem = !result_.error.empty()
                       ? "recording stopped: " + result_.error
                       : writer_.path() + ": the disk does not keep up (" + std::to_string(max_queued_) +
                             " frames queued); frames are left out of the recording";
      }
      reported = true;
      return false;
    }
    if (!spare_.empty()) {
      buffer = std::move(spare_.back());
      spare_.pop_back();
    }
  }
  // The copy is made outside the lock: the writer thread goes on meanwhile.
  buffer.assign(depth, depth + pixels_);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back({device_timestamp_us, std::move(buffer)});
  }
  cv_.notify_one();
  return true;
}

void QueuedOniWriter::Loop() {
  while (true) {
    Item item;
    bool failed;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      cv_.wait(lock, [this] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;
      item = std::move(queue_.front());
      queue_.pop_front();
      failed = !result_.error.empty();
    }
    std::string error;
    if (!failed) {
      try {
        writer_.Write(item.timestamp_us, item.depth.data());
      } catch (const std::invalid_argument&) {
        failed = true;  // a frame the codec cannot hold: left out, the next ones go on
      } catch (const std::exception& e) {
        error = e.what();
      }
    }
    std::lock_guard<std::mutex> lock(mutex_);
    if (failed || !error.empty()) ++result_.dropped;
    if (result_.error.empty()) result_.error = error;
    if (spare_.size() < 4) spare_.push_back(std::move(item.depth));
  }
}

QueuedOniWriter::Result QueuedOniWriter::Close() {
  std::lock_guard<std::mutex> close_lock(close_mutex_);
  if (closed_) return result_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    closing_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  try {
    writer_.Close();
  } catch (const std::exception& e) {
    if (result_.error.empty()) result_.error = e.what();
  }
  result_.frames = writer_.frames();
  result_.first_timestamp_us = writer_.first_timestamp_us();
  closed_ = true;
  return result_;
}

}  // namespace voxmocap::capture
