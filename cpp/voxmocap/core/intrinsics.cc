#include "voxmocap/core/intrinsics.h"

#include <cmath>

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

using json_util::Json;

Intrinsics Intrinsics::XtionDefault() { return Intrinsics{}; }

bool Intrinsics::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

Eigen::Vector2d Intrinsics::Project(const Eigen::Vector3d& p) const {
  const double x = p.x() / p.z();
  const double y = p.y() / p.z();
  if (!HasDistortion()) return {fx * x + cx, fy * y + cy};
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {fx * xd + cx, fy * yd + cy};
}

Eigen::Vector2d Intrinsics::Unproject(double u, double v) const {
  const double xd = (u - cx) / fx;
  const double yd = (v - cy) / fy;
  if (!HasDistortion()) return {xd, yd};
  const double k1 = distortion[0], k2 = distortion[1], p1 = distortion[2], p2 = distortion[3],
               k3 = distortion[4];
  double x = xd, y = yd;
  // Twenty iterations converge to well under 1e-6 px for Xtion-class lenses.
  for (int i = 0; i < 20; ++i) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
    const double dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
    x = (xd - dx) / radial;
    y = (yd - dy) / radial;
  }
  return {x, y};
}

void Intrinsics::Validate(const std::string& where) const {
  VOXMOCAP_CHECK(width > 0 && width <= 16384, where << ".width: must be in 1..16384, got " << width);
  VOXMOCAP_CHECK(height > 0 && height <= 16384,
                 where << ".height: must be in 1..16384, got " << height);
  VOXMOCAP_CHECK(std::isfinite(fx) && fx > 0, where << ".fx: must be a positive focal length, got " << fx);
  VOXMOCAP_CHECK(std::isfinite(fy) && fy > 0, where << ".fy: must be a positive focal length, got " << fy);
  VOXMOCAP_CHECK(std::isfinite(cx), where << ".cx: must be finite, got " << cx);
  VOXMOCAP_CHECK(std::isfinite(cy), where << ".cy: must be finite, got " << cy);
  for (size_t i = 0; i < distortion.size(); ++i) {
    VOXMOCAP_CHECK(std::isfinite(distortion[i]),
                   where << ".distortion[" << i << "]: must be finite, got " << distortion[i]);
  }
}

Json IntrinsicsToJsonObject(const Intrinsics& k) {
  return Json{{"width", k.width}, {"height", k.height}, {"fx", k.fx},       {"fy", k.fy},
              {"cx", k.cx},       {"cy", k.cy},         {"distortion", k.distortion}};
}

std::string Intrinsics::ToJson() const { return IntrinsicsToJsonObject(*this).dump(2); }

Intrinsics IntrinsicsFromJsonObject(const Json& j, const std::string& where) {
  Intrinsics k;
  k.width = json_util::Integer(j, "width", where);
  k.height = json_util::Integer(j, "height", where);
  k.fx = json_util::FiniteNumber(j, "fx", where);
  k.fy = json_util::FiniteNumber(j, "fy", where);
  k.cx = json_util::FiniteNumber(j, "cx", where);
  k.cy = json_util::FiniteNumber(j, "cy", where);
  // Distortion is optional (an ideal pinhole when absent); 4 or 5 terms when present.
  auto it = j.find("distortion");
  if (it != j.end()) {
    VOXMOCAP_CHECK(it->is_array() && (it->size() == 4 || it->size() == 5),
                   where << ".distortion: expected an array of 4 or 5 numbers [k1, k2, p1, p2, k3]");
    for (size_t i = 0; i < it->size(); ++i) {
      VOXMOCAP_CHECK((*it)[i].is_number(), where << ".distortion[" << i << "]: expected a number");
      k.distortion[i] = (*it)[i].get<double>();
    }
  }
  k.Validate(where);
  return k;
}

Intrinsics Intrinsics::FromJson(const std::string& text) {
  return IntrinsicsFromJsonObject(json_util::Parse(text, "intrinsics"), "intrinsics");
}

bool Intrinsics::operator==(const Intrinsics& o) const {
  return width == o.width && height == o.height && fx == o.fx && fy == o.fy && cx == o.cx &&
         cy == o.cy && distortion == o.distortion;
}

}  // namespace voxmocap
