// recording.json as playback and import load it (RecordingInfo::Load, beside a fixed one-sensor
// rig.json): any text is read without fault, a recording that loads names its files by plain
// names inside the folder with counts in range, and it saves and loads back the same.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "fuzz_common.h"
#include "voxmocap/capture/recording.h"

using namespace voxmocap;
using namespace voxmocap::capture;

namespace {

std::string TempFolder(const char* what) {
  const char* dir = std::getenv("TMPDIR");
  const std::string path =
      std::string(dir ? dir : "/tmp") + "/voxmocap-fuzz-recording-" + what + "-" + std::to_string(::getpid());
  ::mkdir(path.c_str(), 0755);
  return path;
}

// The rig the seeds (tools/fuzz_seeds.py) are written for: one sensor, xtion1.
void WriteRig(const std::string& folder) {
  Rig rig;
  Sensor sensor;
  sensor.name = "xtion1";
  sensor.intrinsics = Intrinsics::XtionDefault();
  rig.sensors.push_back(sensor);
  rig.Save(folder + "/rig.json");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string in = TempFolder("in"), out = TempFolder("out");
  static const bool rigs_written = (WriteRig(in), WriteRig(out), true);
  (void)rigs_written;
  {
    std::ofstream f(in + "/recording.json", std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  VOXMOCAP_FUZZ_BORDER({
    const RecordingInfo info = RecordingInfo::Load(in);
    if (info.sensors.size() != info.rig.sensors.size()) __builtin_trap();
    for (const RecordingSensor& s : info.sensors) {
      if (s.file.empty() || s.file.find('/') != std::string::npos || s.file == "." || s.file == "..") __builtin_trap();
      if (s.frames < 0 || s.first_timestamp_us < -1) __builtin_trap();
    }
    if (!(info.frame_rate_hz > 0) || info.start_unix_us < 0) __builtin_trap();
    info.Save(out);
    const RecordingInfo back = RecordingInfo::Load(out);
    if (back.complete != info.complete || back.start_time_utc != info.start_time_utc ||
        back.start_unix_us != info.start_unix_us || back.frame_rate_hz != info.frame_rate_hz ||
        back.sensors.size() != info.sensors.size())
      __builtin_trap();
    for (size_t i = 0; i < info.sensors.size(); ++i) {
      const RecordingSensor& a = info.sensors[i];
      const RecordingSensor& b = back.sensors[i];
      if (a.name != b.name || a.file != b.file || a.uri != b.uri || a.serial != b.serial || a.frames != b.frames ||
          a.first_timestamp_us != b.first_timestamp_us)
        __builtin_trap();
    }
  });
  return 0;
}
