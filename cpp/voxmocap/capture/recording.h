// Recordings: one .oni file a sensor (OpenNI2's format, written by OniWriter) in a folder with
// rig.json and recording.json (rig sensors, device serials, start time, frame counts).
//
//   recording.json  {"format": "voxmocap-recording", "format_version": 1, "complete": true,
//                    "start_time_utc": "...", "start_unix_us": ..., "frame_rate_hz": 30,
//                    "sensors": [{"name", "file", "uri", "serial", "frames", "first_timestamp_us"}]}
//
// recording.json is written when recording starts (complete: false) and again when it
// stops; a folder whose recording was cut off (SIGKILL, full disk) still names its files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "voxmocap/capture/source.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::capture {

struct RecordingSensor {
  std::string name;
  std::string file;  // relative to the folder
  std::string uri;
  std::string serial;
  int64_t frames = 0;
  // The device timestamp of the file's first frame (the file's times start at 0); -1 when
  // the file holds no frame (or the source was closed before the recording).
  int64_t first_timestamp_us = -1;
};

struct RecordingInfo {
  Rig rig;
  bool complete = false;
  std::string start_time_utc;
  int64_t start_unix_us = 0;
  double frame_rate_hz = 30.0;
  std::vector<RecordingSensor> sensors;

  // Throws std::invalid_argument naming the file and field.
  static RecordingInfo Load(const std::string& folder);
  void Save(const std::string& folder) const;
};

// What a walk over an .oni file's records finds. OpenNI2's player trusts the file; this
// check runs first, so that a damaged file is refused or cut to what is sound instead of
// being handed to it.
struct OniFileCheck {
  bool sound = false;           // header and every record well formed, end record present
  int64_t frames = 0;           // new-data records (frames) in the sound part
  int64_t max_stream_frames = 0;  // of those, the most one stream (node) holds
  int64_t sound_bytes = 0;      // length of the well-formed prefix
  int64_t file_bytes = 0;
  std::string problem;          // why it is not sound
};
OniFileCheck InspectOniFile(const std::string& path);

// Throws std::runtime_error naming the file and what is wrong unless InspectOniFile finds
// it sound; else returns what it found.
OniFileCheck CheckOniFile(const std::string& path);

// Writes to `out` the sound prefix of the .oni file at `path` (its whole frames), closed as
// a finished recording is closed: an end record, and the header's node count (OpenNI2's
// recorder writes it only when a recording stops; its cut files keep 0 there, and
// OpenNI2's player would then index past its node table). Returns the frames written; std::runtime_error naming the
// file when no whole frame precedes the damage.
int64_t WriteOniSoundPrefix(const std::string& path, const std::string& out);

// Records every sensor of a device source while it lives (or until Stop()).
class Recording {
 public:
  // Creates `folder` (which must not hold a recording yet), writes rig.json and
  // recording.json, and starts an .oni writer for each sensor: every frame its reader reads
  // from then on is recorded.
  Recording(Source& source, const std::string& folder);
  ~Recording();
  Recording(const Recording&) = delete;
  Recording& operator=(const Recording&) = delete;

  // Closes every .oni file and completes recording.json; idempotent.
  RecordingInfo Stop();
  const std::string& folder() const { return folder_; }

 private:
  Source& source_;
  std::string folder_;
  RecordingInfo info_;
  bool stopped_ = false;
};

// Plays a recording folder: its rig and one .oni a sensor (see OpenOniFiles).
std::unique_ptr<Source> OpenRecording(const std::string& folder, const SourceOptions& options = {});

}  // namespace voxmocap::capture
