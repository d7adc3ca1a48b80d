// rig.json (Rig::FromJson) and intrinsics JSON. A rig that loads validates, round-trips
// through its JSON, and its sensors project without fault.
#include <string>

#include "fuzz_common.h"
#include "voxmocap/core/rig.h"

using namespace voxmocap;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  VOXMOCAP_FUZZ_BORDER({
    const Rig rig = Rig::FromJson(text);
    rig.Validate();
    const Rig back = Rig::FromJson(rig.ToJson());
    if (back.sensors.size() != rig.sensors.size()) __builtin_trap();
    for (size_t i = 0; i < rig.sensors.size(); ++i) {
      const Sensor& s = rig.sensors[i];
      if (back.sensors[i].name != s.name || back.sensors[i].time_offset_us != s.time_offset_us ||
          !(back.sensors[i].intrinsics == s.intrinsics))
        __builtin_trap();
      rig.IndexOf(s.name);
      (void)s.CameraFromWorld();
    }
  });
  VOXMOCAP_FUZZ_BORDER({ Intrinsics::FromJson(text).Validate("intrinsics"); });
  return 0;
}
