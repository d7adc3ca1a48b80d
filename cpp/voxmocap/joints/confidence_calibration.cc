#include "voxmocap/joints/confidence_calibration.h"

#include <algorithm>
#include <cmath>

#include "voxmocap/core/check.h"

namespace voxmocap {

bool ConfidenceCalibration::Empty() const {
  return std::all_of(confidence.begin(), confidence.end(), [](const std::vector<double>& k) { return k.empty(); });
}

double ConfidenceCalibration::Apply(int joint, double raw) const {
  const std::vector<double>& x = confidence[joint];
  const std::vector<double>& y = probability[joint];
  if (x.empty()) return raw;
  if (raw <= x.front()) return y.front();
  if (raw >= x.back()) return y.back();
  const size_t i = static_cast<size_t>(std::upper_bound(x.begin(), x.end(), raw) - x.begin());
  const double t = (raw - x[i - 1]) / (x[i] - x[i - 1]);
  return y[i - 1] + t * (y[i] - y[i - 1]);
}

void ConfidenceCalibration::Validate() const {
  for (int j = 0; j < kNumJoints; ++j) {
    const std::vector<double>& x = confidence[j];
    const std::vector<double>& y = probability[j];
    const std::string where = std::string("confidence calibration of '") + kJointNames[j] + "'";
    VOXMOCAP_CHECK(x.size() == y.size(), where << ": " << x.size() << " confidences but " << y.size()
                                                << " probabilities");
    if (x.empty()) continue;
    VOXMOCAP_CHECK(x.size() >= 2, where << ": needs at least 2 knots, got " << x.size());
    for (size_t i = 0; i < x.size(); ++i) {
      VOXMOCAP_CHECK(std::isfinite(x[i]) && x[i] >= 0 && x[i] <= 1 && std::isfinite(y[i]) && y[i] >= 0 && y[i] <= 1,
                     where << ": knot " << i << " (" << x[i] << ", " << y[i] << ") must lie in [0, 1]");
      if (i > 0) {
        VOXMOCAP_CHECK(x[i] > x[i - 1], where << ": the confidences must increase (knot " << i << ")");
        VOXMOCAP_CHECK(y[i] >= y[i - 1], where << ": the probabilities must not decrease (knot " << i << ")");
      }
    }
  }
}

}  // namespace voxmocap
