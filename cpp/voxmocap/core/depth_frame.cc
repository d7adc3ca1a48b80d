#include "voxmocap/core/depth_frame.h"

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

using json_util::Json;

namespace {
constexpr char kBase64Alphabet[] =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string Base64Encode(const std::vector<uint8_t>& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t chunk = static_cast<uint32_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) chunk |= static_cast<uint32_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) chunk |= bytes[i + 2];
    out.push_back(kBase64Alphabet[(chunk >> 18) & 63]);
    out.push_back(kBase64Alphabet[(chunk >> 12) & 63]);
    out.push_back(i + 1 < bytes.size() ? kBase64Alphabet[(chunk >> 6) & 63] : '=');
    out.push_back(i + 2 < bytes.size() ? kBase64Alphabet[chunk & 63] : '=');
  }
  return out;
}

std::vector<uint8_t> Base64Decode(const std::string& text, const std::string& where) {
  VOXMOCAP_CHECK(text.size() % 4 == 0, where << ": base64 length must be a multiple of 4");
  auto value = [&](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    VOXMOCAP_CHECK(false, where << ": invalid base64 character");
    return 0;
  };
  std::vector<uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    const bool pad2 = text[i + 2] == '=', pad3 = text[i + 3] == '=';
    VOXMOCAP_CHECK(!(pad2 && !pad3) && (i + 4 == text.size() || !pad3),
                   where << ": misplaced base64 padding");
    uint32_t chunk = (value(text[i]) << 18) | (value(text[i + 1]) << 12) |
                     (pad2 ? 0 : value(text[i + 2]) << 6) | (pad3 ? 0 : value(text[i + 3]));
    out.push_back((chunk >> 16) & 255);
    if (!pad2) out.push_back((chunk >> 8) & 255);
    if (!pad3) out.push_back(chunk & 255);
  }
  return out;
}
}  // namespace

void DepthFrame::Validate() const {
  VOXMOCAP_CHECK(width > 0 && height > 0,
                 "depth_frame: width and height must be positive, got " << width << "x" << height);
  VOXMOCAP_CHECK(depth_mm.size() == static_cast<size_t>(width) * height,
                 "depth_frame.depth_mm: expected " << width << "x" << height << " = "
                                                   << static_cast<size_t>(width) * height
                                                   << " pixels, got " << depth_mm.size());
}

std::string DepthFrame::ToJson() const {
  Validate();
  std::vector<uint8_t> bytes(depth_mm.size() * 2);
  for (size_t i = 0; i < depth_mm.size(); ++i) {
    bytes[2 * i] = depth_mm[i] & 255;
    bytes[2 * i + 1] = depth_mm[i] >> 8;
  }
  Json j{{"sensor", sensor},
         {"timestamp_us", timestamp_us},
         {"width", width},
         {"height", height},
         {"encoding", "uint16_le_base64"},
         {"depth_mm", Base64Encode(bytes)}};
  return j.dump();
}

DepthFrame DepthFrame::FromJson(const std::string& text) {
  const std::string where = "depth_frame";
  const Json j = json_util::Parse(text, where);
  DepthFrame f;
  f.sensor = json_util::String(j, "sensor", where);
  const Json& t = json_util::Require(j, "timestamp_us", where);
  VOXMOCAP_CHECK(t.is_number_integer(), where << ".timestamp_us: expected an integer");
  f.timestamp_us = t.get<int64_t>();
  f.width = json_util::Integer(j, "width", where);
  f.height = json_util::Integer(j, "height", where);
  VOXMOCAP_CHECK(f.width > 0 && f.height > 0 && f.width <= 16384 && f.height <= 16384,
                 where << ".width/height: must be in 1..16384, got " << f.width << "x" << f.height);
  const std::string encoding = json_util::String(j, "encoding", where);
  VOXMOCAP_CHECK(encoding == "uint16_le_base64",
                 where << ".encoding: expected 'uint16_le_base64', got '" << encoding << "'");
  const std::vector<uint8_t> bytes =
      Base64Decode(json_util::String(j, "depth_mm", where), where + ".depth_mm");
  const size_t pixels = static_cast<size_t>(f.width) * f.height;
  VOXMOCAP_CHECK(bytes.size() == 2 * pixels, where << ".depth_mm: expected " << pixels
                                                   << " pixels, got " << bytes.size() / 2.0);
  f.depth_mm.resize(pixels);
  for (size_t i = 0; i < pixels; ++i) f.depth_mm[i] = bytes[2 * i] | (bytes[2 * i + 1] << 8);
  return f;
}

Eigen::Vector3d BackProjectPixel(const Sensor& sensor, double col, double row, double depth_mm) {
  const Eigen::Vector2d xy = sensor.intrinsics.Unproject(col, row);
  const double z = depth_mm * 1e-3;
  const Eigen::Vector4d p_camera(xy.x() * z, xy.y() * z, z, 1.0);
  return (sensor.world_from_camera * p_camera).head<3>();
}

void CheckImageSize(const Sensor& sensor, int width, int height, const std::string& what) {
  VOXMOCAP_CHECK(width == sensor.intrinsics.width && height == sensor.intrinsics.height,
                 what << ": image is " << width << "x" << height << " but sensor '" << sensor.name
                      << "' is " << sensor.intrinsics.width << "x" << sensor.intrinsics.height);
}

namespace {

// Calls emit(point) for the world point (float) of every valid pixel of rows
// [row_begin, row_end), of label `label` when labels are given, in row-major order: the one
// definition of a back-projected pixel that BackProject and GrowBackProjectedBox share.
template <typename Emit>
void ForEachBackProjected(const Sensor& sensor, const DepthView& depth, const LabelView* labels, int label,
                          int row_begin, int row_end, Emit emit) {
  CheckImageSize(sensor, depth.width, depth.height, "back_project depth");
  if (labels) CheckImageSize(sensor, labels->width, labels->height, "back_project labels");
  VOXMOCAP_CHECK(row_begin >= 0 && row_begin <= row_end && row_end <= depth.height,
                 "back_project: rows [" << row_begin << ", " << row_end << ") of " << depth.height);
  const Eigen::Matrix3d r = sensor.world_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d t = sensor.world_from_camera.block<3, 1>(0, 3);
  const bool distorted = sensor.intrinsics.HasDistortion();
  const Intrinsics& k = sensor.intrinsics;
  for (int row = row_begin; row < row_end; ++row) {
    const uint16_t* d_row = depth.data + static_cast<size_t>(row) * depth.width;
    const uint8_t* l_row = labels ? labels->data + static_cast<size_t>(row) * labels->width : nullptr;
    for (int col = 0; col < depth.width; ++col) {
      const uint16_t d = d_row[col];
      if (d == 0) continue;
      if (l_row && l_row[col] != label) continue;
      const Eigen::Vector2d xy =
          distorted ? k.Unproject(col, row) : Eigen::Vector2d((col - k.cx) / k.fx, (row - k.cy) / k.fy);
      const double z = d * 1e-3;
      emit((r * Eigen::Vector3d(xy.x() * z, xy.y() * z, z) + t).cast<float>());
    }
  }
}

}  // namespace

int64_t GrowBackProjectedBox(const Sensor& sensor, const DepthView& depth, const LabelView* labels, int label,
                             int row_begin, int row_end, Eigen::Vector3f* lo, Eigen::Vector3f* hi) {
  int64_t count = 0;
  ForEachBackProjected(sensor, depth, labels, label, row_begin, row_end, [&](const Eigen::Vector3f& p) {
    *lo = lo->cwiseMin(p);
    *hi = hi->cwiseMax(p);
    ++count;
  });
  return count;
}

std::vector<Eigen::Vector3f> BackProject(const Sensor& sensor, const DepthView& depth,
                                         const LabelView* labels, int label) {
  std::vector<Eigen::Vector3f> points;
  ForEachBackProjected(sensor, depth, labels, label, 0, depth.height,
                       [&](const Eigen::Vector3f& p) { points.push_back(p); });
  return points;
}

}  // namespace voxmocap
