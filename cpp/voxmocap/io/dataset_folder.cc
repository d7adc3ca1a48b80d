#include "voxmocap/io/dataset_folder.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

using json_util::Json;

namespace {

constexpr char kFormat[] = "voxmocap-dataset";
constexpr int kFormatVersion = 1;

std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  VOXMOCAP_CHECK(in.good(), path << ": cannot open");
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(field);
  if (!line.empty() && line.back() == ',') fields.emplace_back();
  return fields;
}

bool ParseInt64(const std::string& text, int64_t* value) {
  if (text.empty()) return false;
  size_t used = 0;
  try {
    *value = std::stoll(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used == text.size();
}

bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

}  // namespace

DatasetFolder DatasetFolder::Open(const std::string& path) {
  DatasetFolder d;
  d.path = path;
  const std::string meta_path = path + "/dataset.json";
  VOXMOCAP_CHECK(FileExists(meta_path), path << ": no dataset.json (not a dataset, or an unfinished one)");
  const Json meta = json_util::Parse(ReadText(meta_path), meta_path);
  json_util::RequireObject(meta, meta_path);
  VOXMOCAP_CHECK(json_util::String(meta, "format", meta_path) == kFormat,
                 meta_path << ": format must be '" << kFormat << "'");
  VOXMOCAP_CHECK(json_util::Integer(meta, "format_version", meta_path) == kFormatVersion,
                 meta_path << ": this build reads format_version " << kFormatVersion);
  const Json& sensors = json_util::Require(meta, "sensors", meta_path);
  VOXMOCAP_CHECK(sensors.is_array(), meta_path << ".sensors: expected an array of names");
  for (const Json& s : sensors) {
    VOXMOCAP_CHECK(s.is_string(), meta_path << ".sensors: expected an array of names");
    d.sensors.push_back(s.get<std::string>());
  }
  d.frame_rate_hz = json_util::FiniteNumber(meta, "frame_rate_hz", meta_path);
  VOXMOCAP_CHECK(d.frame_rate_hz > 0, meta_path << ".frame_rate_hz: must be > 0");
  const Json& sequences = json_util::Require(meta, "sequences", meta_path);
  VOXMOCAP_CHECK(sequences.is_array(), meta_path << ".sequences: expected an array");
  for (size_t i = 0; i < sequences.size(); ++i) {
    const std::string where = meta_path + ".sequences[" + std::to_string(i) + "]";
    DatasetSequenceEntry e;
    e.name = json_util::String(sequences[i], "name", where);
    e.num_frames = json_util::Integer(sequences[i], "num_frames", where);
    VOXMOCAP_CHECK(e.num_frames >= 0, where << ".num_frames: must be >= 0");
    d.sequences.push_back(e);
  }
  if (meta.contains("background_frames")) {
    d.background_frames = json_util::Integer(meta, "background_frames", meta_path);
    VOXMOCAP_CHECK(d.background_frames >= 0, meta_path << ".background_frames: must be >= 0");
  }
  d.rig = Rig::Load(path + "/rig.json");
  VOXMOCAP_CHECK(d.rig.sensors.size() == d.sensors.size(),
                 meta_path << ": " << d.sensors.size() << " sensors, rig.json has " << d.rig.sensors.size());
  for (size_t s = 0; s < d.sensors.size(); ++s) {
    VOXMOCAP_CHECK(d.rig.sensors[s].name == d.sensors[s],
                   meta_path << ": sensor " << s << " is '" << d.sensors[s] << "', rig.json's is '"
                             << d.rig.sensors[s].name << "'");
  }
  return d;
}

const DatasetSequenceEntry& DatasetFolder::Sequence(const std::string& name) const {
  VOXMOCAP_CHECK(!sequences.empty(), path << ": the dataset has no sequences");
  if (name.empty()) return sequences.front();
  std::ostringstream known;
  for (const auto& s : sequences) {
    if (s.name == name) return s;
    known << " '" << s.name << "'";
  }
  VOXMOCAP_CHECK(false, path << ": no sequence '" << name << "' (has" << known.str() << ")");
  return sequences.front();
}

std::vector<std::vector<int64_t>> DatasetFolder::SensorTimestampsUs(const std::string& sequence) const {
  const DatasetSequenceEntry& seq = Sequence(sequence);
  const int n = seq.num_frames;
  std::vector<int64_t> frame_times(n);
  const int64_t period_us = static_cast<int64_t>(std::llround(1e6 / frame_rate_hz));
  for (int f = 0; f < n; ++f) frame_times[f] = f * period_us;

  const std::string folder = path + "/" + seq.name;
  std::string line;
  {
    std::ifstream joints(folder + "/joints.csv");
    if (joints.good() && std::getline(joints, line)) {
      while (std::getline(joints, line)) {
        const auto fields = SplitCsvLine(line);
        int64_t frame = 0, stamp = 0;
        if (fields.size() >= 2 && ParseInt64(fields[0], &frame) && ParseInt64(fields[1], &stamp) &&
            frame >= 0 && frame < n) {
          frame_times[frame] = stamp;
        }
      }
    }
  }
  std::vector<std::vector<int64_t>> stamps(sensors.size(), frame_times);
  const std::string stamps_path = folder + "/timestamps.csv";
  std::ifstream in(stamps_path);
  if (!in.good()) return stamps;
  std::map<std::string, int> column;
  for (size_t s = 0; s < sensors.size(); ++s) column[sensors[s]] = static_cast<int>(s);
  VOXMOCAP_CHECK(std::getline(in, line) && line == "frame,sensor,timestamp_us",
                 stamps_path << ": header must be frame,sensor,timestamp_us");
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.empty()) continue;
    const auto fields = SplitCsvLine(line);
    int64_t frame = 0, stamp = 0;
    VOXMOCAP_CHECK(fields.size() == 3 && ParseInt64(fields[0], &frame) && ParseInt64(fields[2], &stamp),
                   stamps_path << ": line " << line_number << ": expected frame,sensor,timestamp_us");
    auto it = column.find(fields[1]);
    VOXMOCAP_CHECK(it != column.end() && frame >= 0 && frame < n,
                   stamps_path << ": line " << line_number << ": unknown sensor or frame (" << fields[1]
                               << ", " << frame << ")");
    stamps[it->second][frame] = stamp;
  }
  return stamps;
}

std::string DatasetFolder::DepthPath(const std::string& sequence, int sensor, int frame) const {
  VOXMOCAP_CHECK(sensor >= 0 && sensor < static_cast<int>(sensors.size()), "sensor index out of range");
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.png", frame);
  return path + "/" + Sequence(sequence).name + "/depth/" + sensors[sensor] + "/" + name;
}

std::string DatasetFolder::BackgroundPath(int sensor, int frame) const {
  VOXMOCAP_CHECK(sensor >= 0 && sensor < static_cast<int>(sensors.size()), "sensor index out of range");
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.png", frame);
  return path + "/background/" + sensors[sensor] + "/" + name;
}

}  // namespace voxmocap
