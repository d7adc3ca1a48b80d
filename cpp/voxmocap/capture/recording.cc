#include "voxmocap/capture/recording.h"

#include <OpenNI.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "voxmocap/capture/openni_source.h"
#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap::capture {

using json_util::Json;

namespace {

constexpr char kFormat[] = "voxmocap-recording";
constexpr int kFormatVersion = 1;
// Beyond these a field is a broken file, not a recording.
constexpr double kMaxFrameRateHz = 1000.0;
constexpr int64_t kMaxCount = int64_t{1} << 40;

// An integer field that must lie in [lo, hi] (unsigned values past int64 included, which
// get<int64_t>() would wrap to negatives).
int64_t BoundedInteger(const Json& value, int64_t lo, int64_t hi, const std::string& where) {
  VOXMOCAP_CHECK(value.is_number_integer(), where << ": expected an integer, got " << value.dump());
  VOXMOCAP_CHECK(json_util::InRange(value, lo, hi), where << ": " << value.dump() << " is out of range [" << lo << ", " << hi << "]");
  return value.get<int64_t>();
}

// The .oni layout as OpenNI2's file player reads it (Source/Drivers/OniFile/DataRecords.h):
// a 24-byte file header ("NI10", version, max timestamp, max node id), then records, each
// a header (magic "NIR\0", type, node id, fields size including the header, payload size,
// undo position: 64-bit from file version 1.0.1.0, 32-bit before) then fields and payload.
constexpr uint32_t kRecordMagic = 0x0052494E;
constexpr int kFileHeaderBytes = 24;
constexpr uint32_t kRecordNodeAdded = 0x0D;
constexpr uint32_t kRecordNewData = 0x0A;
constexpr uint32_t kRecordEnd = 0x0B;
constexpr uint32_t kRecordSeekTable = 0x0E;
// OpenNI2's recorder numbers its streams from 1; more than this in one file is damage.
constexpr uint32_t kMaxNodes = 1024;

// The file header's last field: the highest node id its records use.
constexpr size_t kMaxNodeIdOffset = 20;

bool KnownRecordType(uint32_t type) { return type >= 0x02 && type <= 0x0E; }

// The fields a record of this type carries at least, after its header: a frame its
// timestamp (8 bytes) and frame id (4); a node-added record, among others, its frame count,
// first and last timestamps and seek table position (28, which the repair rewrites).
size_t MinimumFieldBytes(uint32_t type) {
  if (type == kRecordNewData) return 12;
  if (type == kRecordNodeAdded) return 28;
  return 0;
}

// Record headers carry a 64-bit undo position from file version 1.0.1.0 on.
size_t RecordHeaderBytes(const std::string& b) {
  const uint8_t major = static_cast<uint8_t>(b[4]), minor = static_cast<uint8_t>(b[5]);
  const uint16_t maintenance = static_cast<uint16_t>(static_cast<uint8_t>(b[6]) | (static_cast<uint8_t>(b[7]) << 8));
  return std::make_tuple(major, minor, maintenance) >= std::make_tuple(uint8_t{1}, uint8_t{0}, uint16_t{1}) ? 28 : 24;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  VOXMOCAP_CHECK_IO(in.good(), path << ": cannot open");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

uint32_t U32(const std::string& b, size_t at) {
  uint32_t v;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

std::string UtcNow(int64_t* unix_us) {
  const auto now = std::chrono::system_clock::now();
  *unix_us = std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count();
  const std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

bool Exists(const std::string& path) {
  struct stat st{};
  return stat(path.c_str(), &st) == 0;
}

// Walks the records; `end_of_sound` is the byte after the last whole frame record (or
// property record before the first frame).
OniFileCheck Walk(const std::string& bytes, int64_t* end_of_frames, uint32_t* max_node_id = nullptr) {
  OniFileCheck c;
  c.file_bytes = static_cast<int64_t>(bytes.size());
  *end_of_frames = 0;
  if (bytes.size() < static_cast<size_t>(kFileHeaderBytes) || bytes.compare(0, 4, "NI10") != 0) {
    c.problem = "not an .oni file (no NI10 header)";
    return c;
  }
  const size_t header = RecordHeaderBytes(bytes);
  size_t pos = kFileHeaderBytes;
  *end_of_frames = pos;
  uint32_t nodes = 0;  // the highest node id of the sound part
  std::map<uint32_t, int64_t> stream_frames;
  while (true) {
    if (pos + header > bytes.size()) {
      c.problem = "cut off at byte " + std::to_string(pos) + " (no end record)";
      break;
    }
    const uint32_t magic = U32(bytes, pos), type = U32(bytes, pos + 4);
    const uint32_t fields = U32(bytes, pos + 12), payload = U32(bytes, pos + 16);
    if (magic != kRecordMagic || !KnownRecordType(type) || fields < header + MinimumFieldBytes(type)) {
      c.problem = "damaged record at byte " + std::to_string(pos);
      break;
    }
    const uint64_t next = static_cast<uint64_t>(pos) + fields + payload;
    if (next > bytes.size()) {
      c.problem = "record at byte " + std::to_string(pos) + " runs past the end of the file (cut off)";
      break;
    }
    if (type == kRecordEnd) {
      // OpenNI2's player sizes its node table by the header: a record beyond it would be
      // written past the table's end.
      const uint32_t declared = U32(bytes, kMaxNodeIdOffset);
      if (nodes > declared) {
        c.problem = "the header declares " + std::to_string(declared) + " nodes, records use node " +
                    std::to_string(nodes) + " (not closed by its recorder, or damaged)";
        break;
      }
      c.sound = true;
      pos = next;
      break;
    }
    const uint32_t node = U32(bytes, pos + 8);
    if (node > kMaxNodes) {
      c.problem = "damaged record at byte " + std::to_string(pos) + " (node id " + std::to_string(node) + ")";
      break;
    }
    if (type == kRecordNewData) {
      ++c.frames;
      c.max_stream_frames = std::max(c.max_stream_frames, ++stream_frames[node]);
    }
    pos = static_cast<size_t>(next);
    if (type != kRecordSeekTable) {
      *end_of_frames = static_cast<int64_t>(pos);
      nodes = std::max(nodes, node);
    }
  }
  c.sound_bytes = c.sound ? static_cast<int64_t>(pos) : *end_of_frames;
  if (max_node_id != nullptr) *max_node_id = nodes;
  return c;
}

}  // namespace

OniFileCheck InspectOniFile(const std::string& path) {
  int64_t end_of_frames = 0;
  return Walk(ReadFile(path), &end_of_frames);
}

OniFileCheck CheckOniFile(const std::string& path) {
  const OniFileCheck c = InspectOniFile(path);
  VOXMOCAP_CHECK_IO(c.sound, path << ": " << c.problem << "; " << c.frames << " whole frames precede it");
  return c;
}

int64_t WriteOniSoundPrefix(const std::string& path, const std::string& out) {
  const std::string bytes = ReadFile(path);
  int64_t end_of_frames = 0;
  uint32_t nodes = 0;
  const OniFileCheck c = Walk(bytes, &end_of_frames, &nodes);
  VOXMOCAP_CHECK_IO(c.frames >= 1, path << ": " << (c.problem.empty() ? "no frame" : c.problem)
                                        << "; no whole frame precedes it, nothing to recover");
  // The prefix ends after the last whole record (a sound file: before its seek table and end).
  std::string fixed = bytes.substr(0, static_cast<size_t>(end_of_frames));
  std::memcpy(fixed.data() + kMaxNodeIdOffset, &nodes, sizeof(nodes));
  const size_t header = RecordHeaderBytes(bytes);
  // A node-added record ends with its frame count, first and last timestamps and the seek
  // table's position (OpenNI2's OniDataRecords.cpp), patched in when the recorder stops: a
  // file cut after that (a copy cut short) points past its end, which the player refuses.
  // They are set to what the prefix holds, with no seek table.
  std::map<uint32_t, std::pair<uint32_t, uint64_t>> kept;  // node -> (frames, last timestamp)
  for (size_t pos = kFileHeaderBytes; pos + header <= fixed.size();) {
    const uint32_t type = U32(fixed, pos + 4), node = U32(fixed, pos + 8);
    if (type == kRecordNewData) {
      uint64_t stamp;
      std::memcpy(&stamp, fixed.data() + pos + header, sizeof(stamp));
      kept[node].first += 1;
      kept[node].second = stamp;
    }
    pos += U32(fixed, pos + 12) + static_cast<size_t>(U32(fixed, pos + 16));
  }
  for (size_t pos = kFileHeaderBytes; pos + header <= fixed.size();) {
    const uint32_t type = U32(fixed, pos + 4), node = U32(fixed, pos + 8), size = U32(fixed, pos + 12);
    if (type == kRecordNodeAdded && size >= header + 28) {
      const uint32_t frames = kept[node].first;
      const uint64_t last = kept[node].second, no_seek_table = 0;
      std::memcpy(fixed.data() + pos + size - 28, &frames, sizeof(frames));
      std::memcpy(fixed.data() + pos + size - 16, &last, sizeof(last));
      std::memcpy(fixed.data() + pos + size - 8, &no_seek_table, sizeof(no_seek_table));
    }
    pos += size + static_cast<size_t>(U32(fixed, pos + 16));
  }
  std::string end(header, '\0');
  const uint32_t fields[] = {kRecordMagic, kRecordEnd, /*node id (ignored)=*/0, static_cast<uint32_t>(header),
                             /*payload=*/0};
  std::memcpy(end.data(), fields, sizeof(fields));  // the undo position stays 0
  fixed += end;
  std::ofstream file(out, std::ios::binary | std::ios::trunc);
  VOXMOCAP_CHECK_IO(file.good(), out << ": cannot write");
  file.write(fixed.data(), static_cast<std::streamsize>(fixed.size()));
  file.close();
  VOXMOCAP_CHECK_IO(file.good(), out << ": write failed");
  return c.frames;
}

RecordingInfo RecordingInfo::Load(const std::string& folder) {
  const std::string path = folder + "/recording.json";
  std::ifstream in(path);
  VOXMOCAP_CHECK(in.good(), folder << ": no recording.json (not a recording)");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const Json j = json_util::Parse(buffer.str(), path);
  json_util::RequireObject(j, path);
  VOXMOCAP_CHECK(json_util::String(j, "format", path) == kFormat, path << ": format must be '" << kFormat << "'");
  VOXMOCAP_CHECK(json_util::Integer(j, "format_version", path) == kFormatVersion,
                 path << ": this build reads format_version " << kFormatVersion);
  RecordingInfo info;
  info.rig = Rig::Load(folder + "/rig.json");
  const Json& complete = json_util::Require(j, "complete", path);
  VOXMOCAP_CHECK(complete.is_boolean(), path << ".complete: expected true or false");
  info.complete = complete.get<bool>();
  info.start_time_utc = json_util::String(j, "start_time_utc", path);
  info.start_unix_us = BoundedInteger(json_util::Require(j, "start_unix_us", path), 0, INT64_MAX, path + ".start_unix_us");
  info.frame_rate_hz = json_util::FiniteNumber(j, "frame_rate_hz", path);
  VOXMOCAP_CHECK(info.frame_rate_hz > 0 && info.frame_rate_hz <= kMaxFrameRateHz,
                 path << ".frame_rate_hz: must be in (0, " << kMaxFrameRateHz << "], got " << info.frame_rate_hz);
  const Json& sensors = json_util::Require(j, "sensors", path);
  VOXMOCAP_CHECK(sensors.is_array(), path << ".sensors: expected an array");
  for (size_t i = 0; i < sensors.size(); ++i) {
    const std::string where = path + ".sensors[" + std::to_string(i) + "]";
    RecordingSensor s;
    s.name = json_util::String(sensors[i], "name", where);
    s.file = json_util::String(sensors[i], "file", where);
    // The file is opened, checked and repaired inside the folder: a name, never a path.
    CheckPathComponent(s.file, where + ".file");
    s.uri = json_util::String(sensors[i], "uri", where);
    s.serial = json_util::String(sensors[i], "serial", where);
    s.frames = BoundedInteger(json_util::Require(sensors[i], "frames", where), 0, kMaxCount, where + ".frames");
    if (sensors[i].contains("first_timestamp_us")) {
      // -1: the file holds no frame.
      s.first_timestamp_us =
          BoundedInteger(sensors[i]["first_timestamp_us"], -1, INT64_MAX, where + ".first_timestamp_us");
    }
    VOXMOCAP_CHECK(s.name == (i < info.rig.sensors.size() ? info.rig.sensors[i].name : std::string()),
                   where << ".name: '" << s.name << "' is not rig sensor " << i);
    info.sensors.push_back(s);
  }
  VOXMOCAP_CHECK(info.sensors.size() == info.rig.sensors.size(),
                 path << ": " << info.sensors.size() << " sensors, rig.json has " << info.rig.sensors.size());
  return info;
}

void RecordingInfo::Save(const std::string& folder) const {
  Json j;
  j["format"] = kFormat;
  j["format_version"] = kFormatVersion;
  j["complete"] = complete;
  j["start_time_utc"] = start_time_utc;
  j["start_unix_us"] = start_unix_us;
  j["frame_rate_hz"] = frame_rate_hz;
  j["sensors"] = Json::array();
  for (const auto& s : sensors) {
    j["sensors"].push_back({{"name", s.name}, {"file", s.file}, {"uri", s.uri}, {"serial", s.serial}, {"frames", s.frames},
                                 {"first_timestamp_us", s.first_timestamp_us}});
  }
  // Written whole, then renamed: a reader never sees half a file.
  const std::string tmp = folder + "/recording.json.tmp";
  {
    std::ofstream out(tmp);
    VOXMOCAP_CHECK_IO(out.good(), tmp << ": cannot write");
    out << j.dump(2) << "\n";
    VOXMOCAP_CHECK_IO(out.good(), tmp << ": write failed");
  }
  VOXMOCAP_CHECK_IO(std::rename(tmp.c_str(), (folder + "/recording.json").c_str()) == 0,
                    folder << "/recording.json: cannot write");
}

Recording::Recording(Source& source, const std::string& folder) : source_(source), folder_(folder) {
  VOXMOCAP_CHECK(!Exists(folder + "/recording.json"), folder << ": a recording is already there");
  if (!Exists(folder)) VOXMOCAP_CHECK_IO(mkdir(folder.c_str(), 0755) == 0, folder << ": cannot create the folder");
  source.rig().Save(folder + "/rig.json");
  info_.rig = source.rig();
  info_.start_time_utc = UtcNow(&info_.start_unix_us);
  info_.frame_rate_hz = source.options().sync.frame_rate_hz;
  const auto bindings = source.bindings();
  for (size_t s = 0; s < bindings.size(); ++s) {
    RecordingSensor r;
    r.name = bindings[s].sensor;
    r.file = r.name + ".oni";
    r.uri = bindings[s].uri;
    r.serial = bindings[s].serial;
    info_.sensors.push_back(r);
  }
  info_.Save(folder);
  for (size_t s = 0; s < info_.sensors.size(); ++s) {
    std::string error;
    if (!source.reader(static_cast<int>(s)).StartRecording(folder + "/" + info_.sensors[s].file, &error)) {
      for (size_t t = 0; t < s; ++t) source.reader(static_cast<int>(t)).StopRecording();
      throw std::runtime_error(error);
    }
  }
}

Recording::~Recording() {
  try {
    Stop();
  } catch (const std::exception&) {
    // A destructor must not throw; Stop() called explicitly reports the failure.
  }
}

RecordingInfo Recording::Stop() {
  if (stopped_) return info_;
  stopped_ = true;
  for (size_t s = 0; s < info_.sensors.size(); ++s) {
    try {
      info_.sensors[s].first_timestamp_us = source_.reader(static_cast<int>(s)).StopRecording();
    } catch (const std::out_of_range&) {
      // The source was closed first: its readers closed the files; the first timestamps
      // are unknown (-1).
    }
  }
  for (auto& s : info_.sensors) {
    const std::string path = folder_ + "/" + s.file;
    s.frames = Exists(path) ? InspectOniFile(path).frames : 0;
  }
  info_.complete = true;
  info_.Save(folder_);
  return info_;
}

std::unique_ptr<Source> OpenRecording(const std::string& folder, const SourceOptions& options) {
  const RecordingInfo info = RecordingInfo::Load(folder);
  std::vector<std::string> paths;
  std::vector<int64_t> first;
  for (const auto& s : info.sensors) {
    paths.push_back(folder + "/" + s.file);
    first.push_back(std::max<int64_t>(s.first_timestamp_us, 0));
  }
  SourceOptions o = options;
  o.sync.frame_rate_hz = info.frame_rate_hz;
  return OpenOniFiles(info.rig, paths, o, first);
}

}  // namespace voxmocap::capture
