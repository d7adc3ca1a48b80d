#include "voxmocap/pipeline/skeleton_pipeline.h"
#include "voxmocap/pipeline/voxel_blocks.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <numeric>
#include <string>

#include "voxmocap/core/check.h"
#include "voxmocap/core/threads.h"

namespace voxmocap {

namespace {

using Clock = std::chrono::steady_clock;

double MillisecondsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

const forest::VoxelForestPredictor& CheckedForest(const std::shared_ptr<const forest::VoxelForestPredictor>& f) {
  VOXMOCAP_CHECK(f != nullptr, "pipeline: no forest");
  // EstimateJoints reads posteriors through the body-part table.
  VOXMOCAP_CHECK(f->num_classes() == kNumParts,
                 "pipeline: the model has " << f->num_classes() << " classes, the body-part table " << kNumParts);
  return *f;
}

// The forest's view of a carving, with its position reference when the model tests positions.
forest::OccupancyView ForestView(const CarveResult& c, bool position) {
  forest::OccupancyView v{c.occupancy.data(), c.grid.size_vox};
  if (position) {
    v.has_reference = true;
    v.reference_vox = PositionReference(c);
  }
  return v;
}

// The same of a carving turned without copying, read through its columns.
forest::OccupancyView ForestView(const TurnedColumns& c, bool position) {
  forest::OccupancyView v{c.source->occupancy.data(), c.grid.size_vox};
  v.columns = c.column_start.data();
  if (position) {
    v.has_reference = true;
    v.reference_vox = PositionReference(c);
  }
  return v;
}

// The parts that feed some joint: all that mean shift reads of the posteriors.
forest::ClassSubset JointParts(const forest::VoxelForestPredictor& f) {
  std::vector<int> parts;
  for (int p = 0; p < kNumParts; ++p) {
    if (kBodyParts[p].feeds_joint >= 0) parts.push_back(p);
  }
  return forest::ClassSubset(f, parts);
}

// The parts that feed the joints of the side axis (shoulders, hips): what the heading's
// refinement reads.
forest::ClassSubset SideAxisParts(const forest::VoxelForestPredictor& f) {
  std::vector<int> parts;
  for (int p = 0; p < kNumParts; ++p) {
    const int j = kBodyParts[p].feeds_joint;
    if (j == kLShoulder || j == kRShoulder || j == kLHip || j == kRHip) parts.push_back(p);
  }
  return forest::ClassSubset(f, parts);
}

// The right-to-left axis of a skeleton (shoulders and hips together), as heading.py's
// side_axis_yaw; false when a joint is missing.
bool SideAxisYaw(const std::array<JointEstimate, kNumJoints>& j, double* yaw) {
  for (int k : {kLShoulder, kRShoulder, kLHip, kRHip}) {
    if (!j[k].found) return false;
  }
  const Eigen::Vector3d side =
      (j[kLShoulder].position_m - j[kRShoulder].position_m) + (j[kLHip].position_m - j[kRHip].position_m);
  if (!(std::hypot(side.x(), side.y()) >= 1e-6)) return false;
  *yaw = std::atan2(side.y(), side.x());
  return true;
}

// Where a joint's pull (towards its parent) points: the parent joint's mode, and for the
// head, which has none, the midpoint of the shoulders' (the neck, below the skull whose
// centre the head part's mode finds: a constant alone misses it on a bent or leaning body).
bool ParentPullTarget(const std::array<JointEstimate, kNumJoints>& modes, int j, Eigen::Vector3d* target) {
  if (j == kHead) {
    if (!modes[kLShoulder].found || !modes[kRShoulder].found) return false;
    *target = 0.5 * (modes[kLShoulder].position_m + modes[kRShoulder].position_m);
    return true;
  }
  if (kJointParent[j] < 0 || !modes[kJointParent[j]].found) return false;
  *target = modes[kJointParent[j]].position_m;
  return true;
}

// The learnt corrections of the modes (in the turned frame), each from the uncorrected modes.
void ApplyJointOffsets(const PipelineConfig& c, std::array<JointEstimate, kNumJoints>* joints) {
  const std::array<JointEstimate, kNumJoints> modes = *joints;
  for (int j = 0; j < kNumJoints; ++j) {
    if (!modes[j].found) continue;
    Eigen::Vector3d p = modes[j].position_m + Eigen::Vector3d(c.turned_joint_constant_m[3 * j], c.turned_joint_constant_m[3 * j + 1],
                                                              c.turned_joint_constant_m[3 * j + 2]);
    const auto pull_towards = [&](const Eigen::Vector3d& target, const std::array<double, 9 * kNumJoints>& pulls) {
      const Eigen::Vector3d d = target - modes[j].position_m;
      const double n = d.norm();
      using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
      if (n > 1e-9) p += Eigen::Map<const RowMajor3>(pulls.data() + 9 * j) * (d / n);
    };
    Eigen::Vector3d target;
    if (ParentPullTarget(modes, j, &target)) pull_towards(target, c.joint_pull_m);
    if (kJointChild[j] >= 0 && modes[kJointChild[j]].found) {
      pull_towards(modes[kJointChild[j]].position_m, c.joint_child_pull_m);
    }
    (*joints)[j].position_m = p;
  }
}

}  // namespace

void PipelineConfig::Validate() const {
  segment.Validate();
  carve.Validate();
  mean_shift.Validate();
  limb_repair.Validate();
  leg_continuity.Validate();
  VOXMOCAP_CHECK(std::isfinite(voxel_size_m) && voxel_size_m > 0, "pipeline.voxel_size_m: must be > 0");
  VOXMOCAP_CHECK(std::isfinite(padding_m) && padding_m >= 0, "pipeline.padding_m: must be >= 0");
  VOXMOCAP_CHECK(min_person_voxels >= 0, "pipeline.min_person_voxels: must be >= 0, got " << min_person_voxels);
  VOXMOCAP_CHECK(min_joint_views >= 0 && min_joint_views <= kMaxSensors,
                 "pipeline.min_joint_views: must be in [0, " << kMaxSensors << "], got " << min_joint_views);
  CheckThreadCount(num_threads, "pipeline.num_threads");
  confidence_calibration.Validate();
  for (int j = 0; j < kNumJoints; ++j) {
    bool finite = std::isfinite(turned_joint_constant_m[3 * j]) && std::isfinite(turned_joint_constant_m[3 * j + 1]) &&
                  std::isfinite(turned_joint_constant_m[3 * j + 2]);
    for (int k = 0; k < 9; ++k) {
      finite = finite && std::isfinite(joint_pull_m[9 * j + k]) && std::isfinite(joint_child_pull_m[9 * j + k]);
    }
    VOXMOCAP_CHECK(finite, "pipeline: the offsets of joint '" << kJointNames[j] << "' must be finite");
  }
  VOXMOCAP_CHECK(sign_sample_every >= 1, "pipeline.sign_sample_every: must be >= 1, got " << sign_sample_every);
  VOXMOCAP_CHECK(refine_heading_passes >= 1 && refine_heading_passes <= 10,
                 "pipeline.refine_heading_passes: must be in [1, 10], got " << refine_heading_passes);
  VOXMOCAP_CHECK(std::isfinite(refine_heading_stop_deg) && refine_heading_stop_deg >= 0,
                 "pipeline.refine_heading_stop_deg: must be >= 0, got " << refine_heading_stop_deg);
  VOXMOCAP_CHECK(std::isfinite(heading_evidence_keep) && heading_evidence_keep >= 0 && heading_evidence_keep < 1,
                 "pipeline.heading_evidence_keep: must be in [0, 1), got " << heading_evidence_keep);
  VOXMOCAP_CHECK(std::isfinite(heading_follow_radius_m) && heading_follow_radius_m >= 0,
                 "pipeline.heading_follow_radius_m: must be >= 0, got " << heading_follow_radius_m);
  VOXMOCAP_CHECK(heading_trees >= 0, "pipeline.heading_trees: must be >= 0 (0: every tree), got " << heading_trees);
  VOXMOCAP_CHECK(heading_axes >= 1 && heading_axes <= 32, "pipeline.heading_axes: must be in [1, 32], got " << heading_axes);
  VOXMOCAP_CHECK(heading_axes_sample_every >= 1,
                 "pipeline.heading_axes_sample_every: must be >= 1, got " << heading_axes_sample_every);
  VOXMOCAP_CHECK(heading_axes_followed >= 1 && heading_axes_followed <= 32,
                 "pipeline.heading_axes_followed: must be in [1, 32], got " << heading_axes_followed);
  VOXMOCAP_CHECK(std::isfinite(heading_switch_margin) && heading_switch_margin >= 0,
                 "pipeline.heading_switch_margin: must be >= 0, got " << heading_switch_margin);
  VOXMOCAP_CHECK(std::isfinite(heading_switch_margin_per_deg) && heading_switch_margin_per_deg >= 0,
                 "pipeline.heading_switch_margin_per_deg: must be >= 0, got " << heading_switch_margin_per_deg);
  for (int side : classify_block_vox) {
    VOXMOCAP_CHECK(side >= 1 && side <= 8, "pipeline.classify_block_vox: each side must be in [1, 8], got " << side);
  }
}

SkeletonPipeline::SkeletonPipeline(Rig rig, std::vector<std::vector<uint16_t>> backgrounds_mm,
                                   std::shared_ptr<const forest::VoxelForestPredictor> forest, PipelineConfig config)
    : rig_(std::move(rig)),
      backgrounds_mm_(std::move(backgrounds_mm)),
      forest_(std::move(forest)),
      joint_parts_(JointParts(CheckedForest(forest_))),
      side_axis_parts_(SideAxisParts(*forest_)),
      config_(std::move(config)) {
  rig_.Validate();
  config_.Validate();
  VOXMOCAP_CHECK(std::abs(forest_->voxel_size_m() - config_.voxel_size_m) <= 1e-9,
                 "pipeline: the model was trained on " << forest_->voxel_size_m() << " m voxels, the pipeline carves "
                                                       << config_.voxel_size_m << " m");
  VOXMOCAP_CHECK(backgrounds_mm_.size() == rig_.sensors.size(),
                 "pipeline: got " << backgrounds_mm_.size() << " backgrounds for " << rig_.sensors.size() << " sensors");
  for (size_t s = 0; s < rig_.sensors.size(); ++s) {
    const Intrinsics& k = rig_.sensors[s].intrinsics;
    VOXMOCAP_CHECK(backgrounds_mm_[s].size() == static_cast<size_t>(k.width) * k.height,
                   "pipeline: background of sensor '" << rig_.sensors[s].name << "' has " << backgrounds_mm_[s].size()
                                                      << " pixels, the sensor " << k.width << "x" << k.height);
  }
}

PipelineResult SkeletonPipeline::Process(const std::vector<DepthView>& depths) const {
  return Process(depths, std::vector<bool>(rig_.sensors.size(), true));
}

PipelineResult SkeletonPipeline::Process(const std::vector<DepthView>& depths, const std::vector<bool>& present) const {
  return Process(depths, present, EarlierHeadings{});
}

namespace {

// What the next frame set follows of a turned person.
EarlierHeading EarlierOf(const PersonSkeleton& s) { return {s.heading, s.heading_evidence}; }

// PipelineConfig::min_joint_views, against the sensors of this frame set (an absent one has
// nothing in view).
void ForgetJointsOutOfViews(const Rig& rig, int min_views, std::array<JointEstimate, kNumJoints>* joints) {
  const int needed = std::min(min_views, static_cast<int>(rig.sensors.size()) - 1);
  if (needed <= 0) return;
  for (JointEstimate& j : *joints) {
    if (j.found && rig.SensorsWithInView(j.position_m) < needed) j = JointEstimate{};
  }
}

void CheckEarlier(const EarlierHeadings& earlier) {
  for (const EarlierHeading& e : earlier) {
    VOXMOCAP_CHECK(std::isfinite(e.heading.yaw_rad) && e.heading.pivot_m.allFinite() && std::isfinite(e.evidence),
                   "pipeline: an earlier heading is not finite");
  }
}

}  // namespace

PipelineResult SkeletonPipeline::Process(const std::vector<DepthView>& depths, const std::vector<bool>& present,
                                         const EarlierHeadings& earlier) const {
  return Process(depths, present, HeadingHandOff{[&earlier] { return earlier; }, nullptr});
}

PipelineResult SkeletonPipeline::Process(const std::vector<DepthView>& depths, const std::vector<bool>& present,
                                         const HeadingHandOff& hand_off) const {
  VOXMOCAP_CHECK(hand_off.followed_axes >= 0 && hand_off.followed_axes <= 32,
                 "pipeline: followed_axes must be in [0, 32] (0: the config's), got " << hand_off.followed_axes);
  VOXMOCAP_CHECK(depths.size() == rig_.sensors.size(),
                 "pipeline: got " << depths.size() << " depth frames for " << rig_.sensors.size() << " sensors");
  VOXMOCAP_CHECK(present.size() == rig_.sensors.size(),
                 "pipeline: got " << present.size() << " presence flags for " << rig_.sensors.size() << " sensors");
  std::vector<DepthView> views, backgrounds;
  for (size_t s = 0; s < rig_.sensors.size(); ++s) {
    if (!present[s]) continue;
    VOXMOCAP_CHECK(depths[s].data != nullptr, "pipeline: no depth frame for sensor '" << rig_.sensors[s].name << "'");
    CheckImageSize(rig_.sensors[s], depths[s].width, depths[s].height, "pipeline depth");
    const Intrinsics& k = rig_.sensors[s].intrinsics;
    views.push_back(depths[s]);
    backgrounds.push_back({backgrounds_mm_[s].data(), k.width, k.height});
  }
  VOXMOCAP_CHECK(!views.empty(), "pipeline: no sensor present in the frame set");
  if (views.size() == rig_.sensors.size()) return ProcessSensors(rig_, views, backgrounds, hand_off);
  Rig subset;
  for (size_t s = 0; s < rig_.sensors.size(); ++s) {
    if (present[s]) subset.sensors.push_back(rig_.sensors[s]);
  }
  return ProcessSensors(subset, views, backgrounds, hand_off);
}

PipelineResult SkeletonPipeline::ProcessSensors(const Rig& rig, const std::vector<DepthView>& depths,
                                                const std::vector<DepthView>& backgrounds,
                                                const HeadingHandOff& hand_off) const {
  const Clock::time_point start = Clock::now();
  PipelineResult out;

  Clock::time_point t = Clock::now();
  const Segmentation seg = SegmentFrameSet(rig, depths, backgrounds, config_.segment);
  out.timings.segment_ms = MillisecondsSince(t);

  t = Clock::now();
  std::vector<SensorImages> images;
  for (size_t s = 0; s < depths.size(); ++s) {
    images.push_back({depths[s], {seg.labels[s].data(), seg.widths[s], seg.heights[s]}});
  }
  std::vector<CarveResult> carved = CarvePersons(rig, images, static_cast<int>(seg.persons.size()),
                                                 config_.voxel_size_m, config_.padding_m, config_.carve);
  out.timings.carve_ms = MillisecondsSince(t);

  const EarlierHeadings earlier = hand_off.earlier ? hand_off.earlier() : EarlierHeadings{};
  CheckEarlier(earlier);
  const int followed_axes = hand_off.followed_axes > 0 ? hand_off.followed_axes : config_.heading_axes_followed;
  std::vector<TurnedPerson> turned;
  for (size_t p = 0; p < seg.persons.size(); ++p) {
    // Seen, but nothing (or too little to be a body) survived carving.
    if (carved[p].NumOccupied() == 0 || carved[p].NumOccupied() < config_.min_person_voxels) continue;
    turned.push_back(TurnPerson(seg.persons[p].id, std::move(carved[p]), earlier, followed_axes, &out.timings));
  }
  if (hand_off.settled) {
    EarlierHeadings headings;
    for (const TurnedPerson& t : turned) headings.push_back(EarlierOf(t.skeleton));
    hand_off.settled(headings);
  }
  for (TurnedPerson& t : turned) {
    out.skeletons.push_back(JointsOfPerson(std::move(t), &out.timings));
    ForgetJointsOutOfViews(rig, config_.min_joint_views, &out.skeletons.back().joints);
  }
  out.timings.total_ms = MillisecondsSince(start);
  return out;
}

namespace {

// The forest's posteriors at those voxels: every class, or a subset's.
std::vector<float> PredictAt(const forest::VoxelForestPredictor& forest, const TurnedColumns& turned,
                             const std::vector<int32_t>& sample, const forest::ClassSubset* subset,
                             const forest::PredictOptions& options) {
  const int64_t m = static_cast<int64_t>(sample.size() / 3);
  std::vector<float> out(static_cast<size_t>(m) * (subset ? subset->num_classes() : kNumParts));
  if (m == 0) return out;
  const forest::OccupancyView grid = ForestView(turned, forest.uses_position());
  if (subset) {
    forest.Predict(grid, sample.data(), m, *subset, out.data(), options);
  } else {
    forest.Predict(grid, sample.data(), m, out.data(), nullptr, options);
  }
  return out;
}

// The mean of each sampled voxel's largest posterior (rows of every class): how sure the
// forest is of a turn.
double SignScore(const std::vector<float>& posteriors) {
  const size_t m = posteriors.size() / kNumParts;
  if (m == 0) return 0;
  double sum = 0;
  for (size_t v = 0; v < m; ++v) {
    const float* row = &posteriors[v * kNumParts];
    sum += *std::max_element(row, row + kNumParts);
  }
  return sum / static_cast<double>(m);
}

// The yaw of the right-to-left axis of the forest's shoulders and hips on the sampled
// voxels (`columns`: their posteriors of `parts`, the side axis's), in the turned frame: the
// correction that would turn the carving as training turned it (by the true axis). False
// when a joint is missing. Only the four joints: each joint's mean shift is its own, so they
// come out the same as among all thirteen, at a third of the cost.
bool SideAxisCorrection(const TurnedColumns& turned, const std::vector<int32_t>& sample,
                        const std::vector<float>& columns, const std::vector<int>& parts,
                        const MeanShiftConfig& mean_shift, double* correction) {
  const int64_t m = static_cast<int64_t>(sample.size() / 3);
  if (m == 0) return false;
  // The sampled voxels' centres, as OccupiedCentres writes them (float of GridSpec::Centre).
  std::vector<float> centres(sample.size());
  for (size_t i = 0; i < sample.size(); i += 3) {
    const Eigen::Vector3d p = turned.grid.Centre(sample[i], sample[i + 1], sample[i + 2]);
    for (int a = 0; a < 3; ++a) centres[i + a] = static_cast<float>(p[a]);
  }
  return SideAxisYaw(EstimateJointsFromParts(centres.data(), columns.data(), m, parts, mean_shift), correction);
}

// Those parts' columns of rows of every class.
std::vector<float> ColumnsOf(const std::vector<float>& posteriors, const std::vector<int>& parts) {
  const size_t m = posteriors.size() / kNumParts, k = parts.size();
  std::vector<float> out(m * k);
  for (size_t v = 0; v < m; ++v) {
    for (size_t c = 0; c < k; ++c) out[v * k + c] = posteriors[v * kNumParts + parts[c]];
  }
  return out;
}

}  // namespace

namespace {

// The earlier heading whose pivot is nearest `pivot_m` and within `radius_m`; null if none.
const EarlierHeading* NearestEarlier(const EarlierHeadings& earlier, const Eigen::Vector2d& pivot_m, double radius_m) {
  const EarlierHeading* best = nullptr;
  double best_d = radius_m;
  for (const EarlierHeading& e : earlier) {
    const double d = (e.heading.pivot_m - pivot_m).norm();
    if (d <= best_d) {
      best_d = d;
      best = &e;
    }
  }
  return best;
}

}  // namespace

EarlierHeadings HeadingsOf(const PipelineResult& result) {
  EarlierHeadings out;
  for (const PersonSkeleton& s : result.skeletons) out.push_back(EarlierOf(s));
  return out;
}

std::tuple<Heading, CarveResult, double> SkeletonPipeline::TurnByForest(const CarveResult& carved,
                                                               const EarlierHeadings& earlier_headings,
                                                               int followed_axes) const {
  Heading axis = EstimateHeading(carved);
  axis.pivot_m = PivotOnHalfVoxels(axis.pivot_m, carved.grid.voxel_size_m);
  const EarlierHeading* earlier = NearestEarlier(earlier_headings, axis.pivot_m, config_.heading_follow_radius_m);
  // Followed, the first axis is the earlier heading's: the shoulder band's major axis is lost
  // whenever the arms reach forward or the trunk twists, while the earlier heading, refined
  // again below, is a few degrees off unless the person spun (heading_axes_followed).
  if (earlier != nullptr && config_.heading_axis_from_earlier) axis.yaw_rad = earlier->heading.yaw_rad;
  const int every = config_.sign_sample_every;
  forest::PredictOptions options;  // the default layout and kernel
  options.num_threads = config_.num_threads;
  options.num_trees = config_.heading_trees;
  // The candidates are read through their columns, sampled without listing their voxels;
  // only the one chosen is listed and copied out.
  const ColumnRuns runs = RunsOfColumns(carved);
  const int num_axes = earlier == nullptr ? config_.heading_axes : followed_axes;
  Heading heading = axis;
  double evidence = 0, best_score = 0;
  int best_every = every;  // the sample the chosen turn's posteriors are of
  TurnedColumns turned;
  std::vector<int32_t> sample;
  std::vector<float> posteriors;
  for (int a = 0; a < num_axes; ++a) {
    Heading candidate = axis;
    candidate.yaw_rad = std::remainder(axis.yaw_rad + a * M_PI / num_axes, 2 * M_PI);
    // The earlier axis is scored as it is without the search, so that it is chosen as it
    // would be alone unless another axis beats it by the margin.
    const bool followed_axis = earlier != nullptr && a == 0;
    const int score_every = num_axes > 1 && !followed_axis ? config_.heading_axes_sample_every : every;
    Heading flipped = candidate;
    flipped.yaw_rad = std::remainder(candidate.yaw_rad + M_PI, 2 * M_PI);
    // Followed, another axis is scored on the half turn within a quarter turn of the earlier
    // heading only (both where it is square to it): a person turns less than a quarter turn
    // between frame sets, and the other half turn would need the whole earlier evidence
    // against it to win.
    int scored = 0;  // -1: `candidate` alone, +1: `flipped` alone, 0: both
    if (earlier != nullptr && a > 0) {
      const double off = std::abs(std::remainder(candidate.yaw_rad - earlier->heading.yaw_rad, 2 * M_PI));
      if (off < M_PI / 2 - 1e-9) scored = -1;
      if (off > M_PI / 2 + 1e-9) scored = 1;
    }
    TurnedColumns one_turned = TurnColumns(carved, runs, candidate, /*list_voxels=*/false);
    std::vector<int32_t> one_sample, other_sample;
    std::vector<float> one, other;
    if (scored <= 0) {
      one_sample = EveryNthVoxel(one_turned, score_every);
      one = PredictAt(*forest_, one_turned, one_sample, nullptr, options);
    }
    // About a pivot on the half-voxel lattice the other half turn is these columns mirrored.
    TurnedColumns half_turned;
    if (scored >= 0) {
      half_turned = HalfTurnColumns(one_turned, axis.pivot_m, /*list_voxels=*/false);
      other_sample = EveryNthVoxel(half_turned, score_every);
      other = PredictAt(*forest_, half_turned, other_sample, nullptr, options);
    }
    // The evidence for the flipped half turn: this frame set's, plus the earlier frame sets'
    // (kept in part) when the flipped turn is the one that follows them. With one half turn
    // scored, that one is taken, its evidence the earlier's kept share.
    const double one_score = SignScore(one), other_score = SignScore(other);
    double for_flip = scored == 0 ? other_score - one_score : 0.0;
    if (earlier != nullptr) {
      const bool flipped_follows =
          std::abs(std::remainder(flipped.yaw_rad - earlier->heading.yaw_rad, 2 * M_PI)) < M_PI / 2;
      for_flip += (flipped_follows ? 1 : -1) * config_.heading_evidence_keep * earlier->evidence;
    }
    const bool flip = scored != 0 ? scored > 0 : for_flip > 0;
    double margin = 0.0;
    if (earlier != nullptr && a > 0) {
      const Heading& taken = flip ? flipped : candidate;
      const double off_deg =
          std::abs(std::remainder(taken.yaw_rad - earlier->heading.yaw_rad, 2 * M_PI)) * 180.0 / M_PI;
      margin = config_.heading_switch_margin + config_.heading_switch_margin_per_deg * std::max(0.0, off_deg - 45.0);
    }
    const double score = (flip ? other_score : one_score) - margin;
    if (a > 0 && score <= best_score) continue;
    best_score = score;
    best_every = score_every;
    evidence = std::abs(for_flip);
    heading = flip ? flipped : candidate;
    turned = flip ? std::move(half_turned) : std::move(one_turned);
    sample = flip ? std::move(other_sample) : std::move(one_sample);
    posteriors = flip ? std::move(other) : std::move(one);
  }
  if (!config_.refine_heading) {
    ListVoxels(&turned);
    return {heading, Materialize(turned), evidence};
  }
  // A twisted trunk's first correction falls short: each pass turns by the corrected axis
  // and measures again, until the correction is small (then it is left) or the passes end.
  // After the sign, only the side axis's parts are read.
  const std::vector<int>& parts = side_axis_parts_.classes();
  std::vector<float> columns;
  if (best_every == every) {
    columns = ColumnsOf(posteriors, parts);
  } else {  // the axes were scored on sparser voxels than the correction measures on
    sample = EveryNthVoxel(turned, every);
    columns = PredictAt(*forest_, turned, sample, &side_axis_parts_, options);
  }
  const double stop_rad = config_.refine_heading_stop_deg * M_PI / 180.0;
  for (int pass = 0; pass < config_.refine_heading_passes; ++pass) {
    double correction = 0;
    if (!SideAxisCorrection(turned, sample, columns, parts, config_.mean_shift, &correction) ||
        std::abs(correction) >= M_PI / 2) {
      break;
    }
    if (pass > 0 && std::abs(correction) < stop_rad) break;
    heading.yaw_rad = std::remainder(heading.yaw_rad + correction, 2 * M_PI);
    turned = TurnColumns(carved, runs, heading, /*list_voxels=*/false);
    if (pass + 1 < config_.refine_heading_passes) {
      sample = EveryNthVoxel(turned, every);
      columns = PredictAt(*forest_, turned, sample, &side_axis_parts_, options);
    }
  }
  ListVoxels(&turned);
  return {heading, Materialize(turned), evidence};
}

SkeletonPipeline::TurnedPerson SkeletonPipeline::TurnPerson(int person_id, CarveResult carved,
                                                            const EarlierHeadings& earlier, int followed_axes,
                                                            StageTimings* timings) const {
  PersonSkeleton out;
  out.person_id = person_id;
  out.num_voxels = carved.NumOccupied();

  if (config_.canonical_heading) {
    const Clock::time_point t = Clock::now();
    if (config_.heading_sign == PipelineConfig::HeadingSign::kForest) {
      auto [heading, turned, evidence] = TurnByForest(carved, earlier, followed_axes);
      out.heading = heading;
      out.heading_evidence = evidence;
      carved = std::move(turned);
    } else {
      out.heading = EstimateHeading(carved);
      carved = TurnToHeading(carved, out.heading);
    }
    timings->turn_ms += MillisecondsSince(t);
  }
  return {std::move(out), std::move(carved)};
}

PersonSkeleton SkeletonPipeline::JointsOfPerson(TurnedPerson person, StageTimings* timings) const {
  PersonSkeleton out = std::move(person.skeleton);
  CarveResult carved = std::move(person.carving);
  Clock::time_point t = Clock::now();
  const forest::OccupancyView grid = ForestView(carved, forest_->uses_position());
  const int64_t n = carved.NumOccupied();
  forest::PredictOptions options;  // the default layout and kernel
  options.num_threads = config_.num_threads;
  // The forest's rows: one a block, or one a voxel when every voxel is classified (no
  // grouping, no spreading).
  const bool every_voxel = config_.classify_block_vox == std::array<int, 3>{1, 1, 1};
  VoxelBlocks blocks;
  if (!every_voxel) blocks = GroupIntoBlocks(carved, config_.classify_block_vox);
  const int32_t* classified = every_voxel ? carved.indices.data() : blocks.representatives.data();
  const int64_t m = every_voxel ? n : blocks.NumBlocks();
  const int k = config_.keep_voxels ? kNumParts : joint_parts_.num_classes();
  std::vector<float> rows(static_cast<size_t>(m) * k);
  if (config_.keep_voxels) {
    forest_->Predict(grid, classified, m, rows.data(), nullptr, options);
  } else {
    forest_->Predict(grid, classified, m, joint_parts_, rows.data(), options);
  }
  // Mean shift's cells: the blocks (their centroids, each weighing its voxels), or every
  // voxel with its block's row.
  const bool on_blocks = !every_voxel && config_.joints_from_blocks;
  std::vector<float> posteriors;
  if (every_voxel) {
    posteriors = std::move(rows);
  } else if (!on_blocks || config_.keep_voxels) {
    posteriors.resize(static_cast<size_t>(n) * k);
    SpreadBlockRows(blocks, rows.data(), k, posteriors.data());
  }
  timings->classify_ms += MillisecondsSince(t);

  t = Clock::now();
  std::vector<float> centres, cell_voxels;
  if (on_blocks) {
    BlockCells(carved, blocks, &centres, &cell_voxels);
  } else {
    centres = OccupiedCentres(carved);
  }
  const float* cell_rows = on_blocks ? rows.data() : posteriors.data();
  const int64_t num_cells = on_blocks ? m : n;
  const float* voxels_of_cell = on_blocks ? cell_voxels.data() : nullptr;
  // The posteriors' columns: every part with keep_voxels, else only those that feed a joint.
  static const std::vector<int> kEveryPart = [] {
    std::vector<int> all(kNumParts);
    std::iota(all.begin(), all.end(), 0);
    return all;
  }();
  const std::vector<int>& parts = config_.keep_voxels ? kEveryPart : joint_parts_.classes();
  JointCells cells;
  out.joints = EstimateJointsFromParts(centres.data(), cell_rows, num_cells, parts, config_.mean_shift, &cells,
                                       voxels_of_cell);
  RepairLimbJoints(centres.data(), cell_rows, num_cells, parts, config_.mean_shift, config_.limb_repair, &out.joints,
                   &cells, voxels_of_cell);
  for (int j = 0; j < kNumJoints; ++j) {
    JointEstimate& e = out.joints[j];
    if (e.found) e.confidence = config_.confidence_calibration.Apply(j, e.confidence);
  }
  if (config_.canonical_heading) {
    ApplyJointOffsets(config_, &out.joints);
    for (JointEstimate& j : out.joints) {
      if (j.found) j.position_m = FromTurned(j.position_m, out.heading);
    }
  }
  timings->joints_ms += MillisecondsSince(t);

  if (config_.keep_voxels) {
    out.turned_carving = std::move(carved);
    out.posteriors = std::move(posteriors);
  }
  return out;
}

}  // namespace voxmocap
