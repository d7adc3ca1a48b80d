#include "voxmocap/core/rig.h"

#include <fstream>
#include <set>
#include <sstream>

#include <Eigen/Dense>

#include "voxmocap/core/check.h"
#include "voxmocap/core/file_util.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

using json_util::Json;

constexpr int kRigFormatVersion = 1;
// Tolerance on |R^T R - I| and |det R - 1|: loose enough for matrices written with
// 6-7 significant digits, tight enough to refuse a scale or shear of 0.1%.
constexpr double kRigidTolerance = 1e-4;

Eigen::Matrix4d Sensor::CameraFromWorld() const {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d r = world_from_camera.block<3, 3>(0, 0);
  inv.block<3, 3>(0, 0) = r.transpose();
  inv.block<3, 1>(0, 3) = -r.transpose() * world_from_camera.block<3, 1>(0, 3);
  return inv;
}

bool Sensor::HasInView(const Eigen::Vector3d& world_m) const {
  const Eigen::Matrix3d r = world_from_camera.block<3, 3>(0, 0);
  const Eigen::Vector3d p = r.transpose() * (world_m - world_from_camera.block<3, 1>(0, 3));
  if (!(p.z() > 0)) return false;
  const Eigen::Vector2d uv = intrinsics.Project(p);
  int col = 0, row = 0;
  return PixelOf(intrinsics, uv.x(), uv.y(), &col, &row);
}

int Rig::SensorsWithInView(const Eigen::Vector3d& world_m) const {
  int n = 0;
  for (const Sensor& s : sensors) n += s.HasInView(world_m);
  return n;
}

void CheckRigidTransform(const Eigen::Matrix4d& m, const std::string& where) {
  VOXMOCAP_CHECK(m.allFinite(), where << ": must be finite");
  VOXMOCAP_CHECK(m(3, 0) == 0 && m(3, 1) == 0 && m(3, 2) == 0 && m(3, 3) == 1,
                 where << ": last row must be [0, 0, 0, 1]");
  const Eigen::Matrix3d r = m.block<3, 3>(0, 0);
  const double orthonormality = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  VOXMOCAP_CHECK(orthonormality < kRigidTolerance,
                 where << ": not a rigid transform (rotation part is not orthonormal, max |R^T R - I| = "
                       << orthonormality << ")");
  VOXMOCAP_CHECK(r.determinant() > 0,
                 where << ": not a rigid transform (rotation part is a reflection, det = "
                       << r.determinant() << ")");
}

void CheckPathComponent(const std::string& name, const std::string& where) {
  VOXMOCAP_CHECK(!name.empty(), where << ": must not be empty");
  VOXMOCAP_CHECK(name.size() <= 255, where << ": longer than 255 bytes");
  VOXMOCAP_CHECK(name != "." && name != "..", where << ": '" << name << "' is not a plain name");
  for (const char c : name) {
    VOXMOCAP_CHECK(c != '/' && c != '\\' && static_cast<unsigned char>(c) >= 0x20 && c != 0x7f,
                   where << ": '" << name << "' must be a plain name (no path separators or control characters)");
  }
}

void Rig::Validate() const {
  VOXMOCAP_CHECK(!sensors.empty(), "rig.sensors: a rig needs at least one sensor");
  VOXMOCAP_CHECK(sensors.size() <= static_cast<size_t>(kMaxSensors),
                 "rig.sensors: " << sensors.size() << " sensors, at most " << kMaxSensors);
  std::set<std::string> names;
  for (size_t i = 0; i < sensors.size(); ++i) {
    const std::string where = "rig.sensors[" + std::to_string(i) + "]";
    VOXMOCAP_CHECK(!sensors[i].name.empty(), where << ".name: must not be empty");
    CheckPathComponent(sensors[i].name, where + ".name");
    VOXMOCAP_CHECK(sensors[i].time_offset_us >= -kMaxTimeOffsetUs && sensors[i].time_offset_us <= kMaxTimeOffsetUs,
                   where << ".time_offset_us: must be within +-" << kMaxTimeOffsetUs << " us, got "
                         << sensors[i].time_offset_us);
    VOXMOCAP_CHECK(names.insert(sensors[i].name).second,
                   where << ".name: duplicate sensor name '" << sensors[i].name << "'");
    sensors[i].intrinsics.Validate(where);
    CheckRigidTransform(sensors[i].world_from_camera, where + ".world_from_camera");
  }
}

int Rig::IndexOf(const std::string& name) const {
  for (size_t i = 0; i < sensors.size(); ++i) {
    if (sensors[i].name == name) return static_cast<int>(i);
  }
  std::ostringstream known;
  for (const auto& s : sensors) known << " '" << s.name << "'";
  VOXMOCAP_CHECK(false, "rig: no sensor named '" << name << "' (the rig has" << known.str() << ")");
  return -1;
}

std::string Rig::ToJson() const {
  Json out;
  out["format_version"] = kRigFormatVersion;
  out["sensors"] = Json::array();
  for (const auto& s : sensors) {
    Json j = IntrinsicsToJsonObject(s.intrinsics);
    j["name"] = s.name;
    Json rows = Json::array();
    for (int r = 0; r < 4; ++r) {
      rows.push_back({s.world_from_camera(r, 0), s.world_from_camera(r, 1),
                      s.world_from_camera(r, 2), s.world_from_camera(r, 3)});
    }
    j["world_from_camera"] = rows;
    j["time_offset_us"] = s.time_offset_us;
    if (!s.device.empty()) j["device"] = s.device;
    out["sensors"].push_back(j);
  }
  return out.dump(2);
}

namespace {
Eigen::Matrix4d MatrixFromJson(const Json& value, const std::string& where) {
  VOXMOCAP_CHECK(value.is_array() && value.size() == 4,
                 where << ": expected a 4x4 array of numbers (4 rows)");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const Json& row = value[r];
    VOXMOCAP_CHECK(row.is_array() && row.size() == 4,
                   where << "[" << r << "]: expected a row of 4 numbers");
    for (int c = 0; c < 4; ++c) {
      VOXMOCAP_CHECK(row[c].is_number(), where << "[" << r << "][" << c << "]: expected a number");
      m(r, c) = row[c].get<double>();
    }
  }
  return m;
}
}  // namespace

Rig Rig::FromJson(const std::string& text) {
  const Json j = json_util::Parse(text, "rig");
  json_util::RequireObject(j, "rig");
  if (j.contains("format_version")) {
    const int version = json_util::Integer(j, "format_version", "rig");
    VOXMOCAP_CHECK(version == kRigFormatVersion, "rig.format_version: this build reads version "
                                                     << kRigFormatVersion << ", the file is version " << version);
  }
  const Json& list = json_util::Require(j, "sensors", "rig");
  VOXMOCAP_CHECK(list.is_array(), "rig.sensors: expected an array of sensors");
  Rig rig;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string where = "rig.sensors[" + std::to_string(i) + "]";
    const Json& js = list[i];
    json_util::RequireObject(js, where);
    Sensor s;
    s.name = json_util::String(js, "name", where);
    s.intrinsics = IntrinsicsFromJsonObject(js, where);
    s.world_from_camera =
        MatrixFromJson(json_util::Require(js, "world_from_camera", where), where + ".world_from_camera");
    if (js.contains("time_offset_us")) {
      const Json& t = js["time_offset_us"];
      VOXMOCAP_CHECK(t.is_number_integer(), where << ".time_offset_us: expected an integer");
      // (get<int64_t> would turn 2^64 - 1 into -1.)
      VOXMOCAP_CHECK(json_util::InRange(t, -kMaxTimeOffsetUs, kMaxTimeOffsetUs),
                     where << ".time_offset_us: must be within +-" << kMaxTimeOffsetUs << " us, got " << t.dump());
      s.time_offset_us = t.get<int64_t>();
    }
    if (js.contains("device")) {
      VOXMOCAP_CHECK(js["device"].is_string(), where << ".device: expected a serial or URI string");
      s.device = js["device"].get<std::string>();
    }
    rig.sensors.push_back(std::move(s));
  }
  rig.Validate();
  return rig;
}

Rig Rig::Load(const std::string& path) {
  const std::string text = ReadFileLimited(path, kMaxRigFileBytes, "rig");
  try {
    return FromJson(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

void Rig::Save(const std::string& path) const {
  Validate();
  const std::string text = ToJson() + "\n";
  WriteFileAtomically(path, text.data(), text.size(), "rig");
}

}  // namespace voxmocap
