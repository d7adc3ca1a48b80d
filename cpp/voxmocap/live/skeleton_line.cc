#include "voxmocap/live/skeleton_line.h"

#include <cmath>
#include <cstdio>

#include "voxmocap/core/body_model_tables.h"

namespace voxmocap::live {

namespace {

// A fixed-point number without trailing zeros ("1.5", "0", "-0.012345"), so that lines stay
// short and read back to the value rounded to `digits`.
void AppendFixed(double v, int digits, std::string* out) {
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  if (n <= 0 || n >= static_cast<int>(sizeof buf)) {
    out->append("null");
    return;
  }
  while (n > 1 && buf[n - 1] == '0') --n;
  if (n > 1 && buf[n - 1] == '.') --n;
  std::string s(buf, n);
  if (s == "-0") s = "0";
  out->append(s);
}

// Names are the rig's sensor names, which Rig::Validate keeps to plain path components;
// quotes, backslashes and control characters are still escaped so that a line is always JSON.
void AppendString(const std::string& s, std::string* out) {
  out->push_back('"');
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      out->push_back('\\');
      out->push_back(static_cast<char>(c));
    } else if (c < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", c);
      out->append(buf);
    } else {
      out->push_back(static_cast<char>(c));
    }
  }
  out->push_back('"');
}

void AppendNames(const std::vector<std::string>& names, std::string* out) {
  out->push_back('[');
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) out->push_back(',');
    AppendString(names[i], out);
  }
  out->push_back(']');
}

}  // namespace

std::string SkeletonLine(const SkeletonLineHeader& header, const std::vector<PersonSkeleton>& persons) {
  std::string out;
  out.reserve(160 + 640 * persons.size());
  out += "{\"timestamp_us\":" + std::to_string(header.timestamp_us) + ",\"frame\":" + std::to_string(header.frame);
  out += ",\"sensors\":";
  AppendNames(header.sensors, &out);
  out += ",\"missing_sensors\":";
  AppendNames(header.missing_sensors, &out);
  out += ",\"persons\":[";
  for (size_t p = 0; p < persons.size(); ++p) {
    const PersonSkeleton& s = persons[p];
    if (p) out.push_back(',');
    out += "{\"id\":" + std::to_string(s.person_id) + ",\"joints\":{";
    auto usable = [&](int j) { return s.joints[j].found && s.joints[j].position_m.allFinite(); };
    for (int j = 0; j < kNumJoints; ++j) {
      if (j) out.push_back(',');
      AppendString(kJointNames[j], &out);
      out.push_back(':');
      if (!usable(j)) {
        out += "null";
        continue;
      }
      out.push_back('[');
      for (int a = 0; a < 3; ++a) {
        if (a) out.push_back(',');
        AppendFixed(s.joints[j].position_m[a], 6, &out);
      }
      out.push_back(']');
    }
    out += "},\"confidence\":{";
    for (int j = 0; j < kNumJoints; ++j) {
      if (j) out.push_back(',');
      AppendString(kJointNames[j], &out);
      out.push_back(':');
      const double c = s.joints[j].confidence;
      AppendFixed(usable(j) && std::isfinite(c) ? c : 0.0, 4, &out);
    }
    out += "}}";
  }
  out += "]}\n";
  return out;
}

}  // namespace voxmocap::live
