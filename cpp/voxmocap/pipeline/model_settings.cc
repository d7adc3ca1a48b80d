#include "voxmocap/pipeline/model_settings.h"

#include <stdexcept>
#include <string>
#include <vector>

#include "voxmocap/core/check.h"
#include "voxmocap/core/json_util.h"

namespace voxmocap {

namespace {

using json_util::Json;

double NumberField(const Json& j, const std::string& key, const std::string& where) {
  return json_util::FiniteNumber(j, key, where);
}

bool BoolField(const Json& j, const std::string& key, const std::string& where) {
  const Json& v = j.at(key);
  VOXMOCAP_CHECK(v.is_boolean(), where << "." << key << ": expected true or false, got " << v.dump());
  return v.get<bool>();
}

MeanShiftConfig MeanShiftOf(const Json& j, MeanShiftConfig c) {
  const std::string where = "model provenance.mean_shift";
  json_util::RequireObject(j, where);
  if (j.contains("start_radius_m")) c.start_radius_m = NumberField(j, "start_radius_m", where);
  if (j.contains("target_radius_m")) c.target_radius_m = NumberField(j, "target_radius_m", where);
  if (j.contains("shrink")) c.shrink = NumberField(j, "shrink", where);
  if (j.contains("min_density_ratio")) c.min_density_ratio = NumberField(j, "min_density_ratio", where);
  if (j.contains("max_iterations")) c.max_iterations = json_util::Integer(j, "max_iterations", where);
  if (j.contains("tolerance_m")) c.tolerance_m = NumberField(j, "tolerance_m", where);
  if (j.contains("min_weight")) c.min_weight = static_cast<float>(NumberField(j, "min_weight", where));
  if (j.contains("min_support")) c.min_support = NumberField(j, "min_support", where);
  if (j.contains("coarse_cell_m")) c.coarse_cell_m = NumberField(j, "coarse_cell_m", where);
  if (j.contains("coarse_min_radius_m")) c.coarse_min_radius_m = NumberField(j, "coarse_min_radius_m", where);
  c.Validate();
  return c;
}

LimbRepairConfig LimbRepairOf(const Json& j, LimbRepairConfig c) {
  const std::string where = "model provenance.limb_pairs";
  json_util::RequireObject(j, where);
  if (j.contains("enabled")) c.enabled = BoolField(j, "enabled", where);
  if (j.contains("min_separation_m")) c.min_separation_m = NumberField(j, "min_separation_m", where);
  if (j.contains("suppression_radius_m")) c.suppression_radius_m = NumberField(j, "suppression_radius_m", where);
  if (j.contains("min_second_share")) c.min_second_share = NumberField(j, "min_second_share", where);
  if (j.contains("feet_follow_knees")) c.feet_follow_knees = BoolField(j, "feet_follow_knees", where);
  if (j.contains("elbow_reach_m")) c.elbow_reach_m = NumberField(j, "elbow_reach_m", where);
  if (j.contains("wrist_reach_m")) c.wrist_reach_m = NumberField(j, "wrist_reach_m", where);
  if (j.contains("min_forearm_m")) c.min_forearm_m = NumberField(j, "min_forearm_m", where);
  if (j.contains("forearm_end_min_weight")) {
    c.forearm_end_min_weight = NumberField(j, "forearm_end_min_weight", where);
  }
  if (j.contains("forearm_end_quantile")) c.forearm_end_quantile = NumberField(j, "forearm_end_quantile", where);
  c.Validate();
  return c;
}

// The joint a provenance entry names (std::invalid_argument for a name no joint has).
int JointOfKey(const std::string& key, const std::string& where) {
  for (int k = 0; k < kNumJoints; ++k) {
    if (key == kJointNames[k]) return k;
  }
  throw std::invalid_argument(where + ": unknown joint '" + key + "'");
}

// A pull: a number (that many metres along the direction: models from before the matrices)
// or a 3 x 3 matrix as three rows of three numbers.
void SetPull(const Json& v, const std::string& where, int joint, std::array<double, 9 * kNumJoints>* pulls) {
  double* m = pulls->data() + 9 * joint;
  if (v.is_number()) {
    for (int k = 0; k < 9; ++k) m[k] = (k % 4 == 0) ? v.get<double>() : 0.0;
    return;
  }
  const auto bad = [&] { return where + ": expected a number or 3 rows of 3 numbers, got " + v.dump(); };
  VOXMOCAP_CHECK(v.is_array() && v.size() == 3, bad());
  for (int r = 0; r < 3; ++r) {
    VOXMOCAP_CHECK(v[r].is_array() && v[r].size() == 3, bad());
    for (int k = 0; k < 3; ++k) {
      VOXMOCAP_CHECK(v[r][k].is_number(), bad());
      m[3 * r + k] = v[r][k].get<double>();
    }
  }
}

void SetJointOffsets(const Json& j, PipelineConfig* c) {
  const std::string where = "model provenance.joint_offsets";
  if (j.is_null()) return;
  json_util::RequireObject(j, where);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int joint = JointOfKey(it.key(), where);
    const std::string at = where + "." + it.key();
    const Json& constant = json_util::Require(it.value(), "constant_m", at);
    VOXMOCAP_CHECK(constant.is_array() && constant.size() == 3,
                   at << ".constant_m: expected 3 numbers, got " << constant.dump());
    for (int a = 0; a < 3; ++a) {
      VOXMOCAP_CHECK(constant[a].is_number(), at << ".constant_m: expected 3 numbers, got " << constant.dump());
      c->turned_joint_constant_m[3 * joint + a] = constant[a].get<double>();
    }
    SetPull(json_util::Require(it.value(), "pull_m", at), at + ".pull_m", joint, &c->joint_pull_m);
    // Absent in models from before the child pull: no pull.
    if (it.value().contains("child_pull_m")) {
      SetPull(it.value().at("child_pull_m"), at + ".child_pull_m", joint, &c->joint_child_pull_m);
    }
  }
}

ConfidenceCalibration ConfidenceCalibrationOf(const Json& j) {
  const std::string where = "model provenance.confidence_calibration";
  ConfidenceCalibration c;
  if (j.is_null()) return c;
  json_util::RequireObject(j, where);
  for (auto it = j.begin(); it != j.end(); ++it) {
    const int joint = JointOfKey(it.key(), where);
    const std::string at = where + "." + it.key();
    for (const char* field : {"confidence", "probability"}) {
      const Json& knots = json_util::Require(it.value(), field, at);
      VOXMOCAP_CHECK(knots.is_array(), at << "." << field << ": expected a list of numbers, got " << knots.dump());
      std::vector<double>& out = std::string(field) == "confidence" ? c.confidence[joint] : c.probability[joint];
      for (const Json& k : knots) {
        VOXMOCAP_CHECK(k.is_number(), at << "." << field << ": expected a list of numbers, got " << knots.dump());
        out.push_back(k.get<double>());
      }
    }
  }
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(where + ": " + e.what());
  }
  return c;
}

}  // namespace

PipelineConfig PipelineConfigOfModel(const forest::Forest& model, PipelineConfig base) {
  PipelineConfig c = std::move(base);
  c.voxel_size_m = model.voxel_size_m;
  const Json p = model.provenance_json.empty() ? Json::object()
                                               : json_util::Parse(model.provenance_json, "model provenance");
  json_util::RequireObject(p, "model provenance");
  c.canonical_heading = p.contains("canonical_heading") && BoolField(p, "canonical_heading", "model provenance");
  c.heading_sign = PipelineConfig::HeadingSign::kFeet;
  if (p.contains("heading_sign")) {
    const std::string sign = json_util::String(p, "heading_sign", "model provenance");
    VOXMOCAP_CHECK(sign == "feet" || sign == "forest",
                   "model provenance.heading_sign: the heading rule '" << sign
                                                          << "' is unknown to this version (known: 'feet', 'forest')");
    c.heading_sign = sign == "forest" ? PipelineConfig::HeadingSign::kForest : PipelineConfig::HeadingSign::kFeet;
  }
  c.mean_shift = p.contains("mean_shift") && !p["mean_shift"].is_null() ? MeanShiftOf(p["mean_shift"], MeanShiftConfig{})
                                                                        : MeanShiftConfig{};
  c.limb_repair = p.contains("limb_pairs") && !p["limb_pairs"].is_null() ? LimbRepairOf(p["limb_pairs"], LimbRepairConfig{})
                                                                         : LimbRepairConfig{};
  c.turned_joint_constant_m.fill(0.0);
  c.joint_pull_m.fill(0.0);
  c.joint_child_pull_m.fill(0.0);
  // The corrections live in the turned frame: a model trained unturned has none to apply.
  if (c.canonical_heading && p.contains("joint_offsets")) SetJointOffsets(p["joint_offsets"], &c);
  c.confidence_calibration =
      p.contains("confidence_calibration") ? ConfidenceCalibrationOf(p["confidence_calibration"]) : ConfidenceCalibration{};
  c.Validate();
  return c;
}

}  // namespace voxmocap
