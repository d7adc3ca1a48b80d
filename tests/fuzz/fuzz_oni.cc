// .oni recordings as voxmocap checks them before OpenNI2's player sees them
// (InspectOniFile), and the repair that --recover runs (WriteOniSoundPrefix): any bytes are
// walked without fault, and a repaired file is always one the walk finds sound, with the
// whole frames it said were there.
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "fuzz_common.h"
#include "voxmocap/capture/recording.h"

using namespace voxmocap::capture;

namespace {

std::string TempPath(const char* what) {
  const char* dir = std::getenv("TMPDIR");
  return std::string(dir ? dir : "/tmp") + "/voxmocap-fuzz-oni-" + what + "-" + std::to_string(::getpid()) + ".oni";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string in = TempPath("in"), out = TempPath("out");
  {
    std::ofstream f(in, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  const OniFileCheck c = InspectOniFile(in);
  if (c.frames < 0 || c.max_stream_frames > c.frames || c.sound_bytes > c.file_bytes) __builtin_trap();
  VOXMOCAP_FUZZ_BORDER({
    const int64_t kept = WriteOniSoundPrefix(in, out);
    const OniFileCheck repaired = InspectOniFile(out);
    if (!repaired.sound || repaired.frames != kept || kept != c.frames) __builtin_trap();
  });
  std::remove(in.c_str());
  std::remove(out.c_str());
  return 0;
}
