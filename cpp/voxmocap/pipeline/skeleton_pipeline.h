// The offline pipeline in one call: depth frames of every sensor in, one skeleton a person
// out. Segment every sensor against its background and match people, carve a grid a person,
// turn it to its canonical heading (when the model was trained so), the forest over its
// voxels, mean shift a joint, back to world coordinates. The stages are the same functions
// a caller would compose (SegmentFrameSet, CarvePersons, EstimateHeading, TurnToHeading,
// VoxelForestPredictor, EstimateJoints) and give the same results; the pipeline saves the
// crossings in between and reads only the posteriors the joints need.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#include "voxmocap/carve/heading.h"
#include "voxmocap/carve/carver.h"
#include "voxmocap/core/rig.h"
#include "voxmocap/forest/predict.h"
#include "voxmocap/joints/confidence_calibration.h"
#include "voxmocap/joints/leg_continuity.h"
#include "voxmocap/joints/limb_repair.h"
#include "voxmocap/joints/mean_shift.h"
#include "voxmocap/segment/person_matching.h"

namespace voxmocap {

struct PipelineConfig {
  SegmentConfig segment;
  CarveConfig carve;
  double voxel_size_m = 0.01;  // must be the model's
  // Around each person's fused points: none by default. What a few views carve beyond the
  // points' box is the visual hull's ghost, not the person (docs/decisions.md has the figures).
  double padding_m = 0.0;
  // A person carved to fewer voxels is not reported (no skeleton, no heading to follow): of a
  // body entering the views at their edge a limb or two survive carving, and the heading
  // guessed from them sends the next frame sets the wrong way. 20 litres: an adult carves to
  // 60-120, a small child to more than 20.
  int64_t min_person_voxels = 20000;
  // A joint placed where fewer sensors than this, or than all but one of the rig's, have it in
  // view is not found: one sensor's carving bounds a limb only in front (the other sensors
  // abstain outside their images), and mean shift there places a walk's first steps into the
  // rig 0.2-0.9 m off. With two sensors one view is what much of the volume has (two at 90
  // degrees share a wedge), and such joints are placed as well as they can be.
  int min_joint_views = 2;
  MeanShiftConfig mean_shift;
  // Limb joints repaired before the learnt corrections (joints/limb_repair.h): knees and
  // feet that mean shift put on one limb, feet on the wrong knee, arm joints out of reach.
  LimbRepairConfig limb_repair;
  // Legs traded back to follow the frame set before (joints/leg_continuity.h). Process decides
  // each frame set alone; whoever hands frame sets on in order applies this to its results
  // (live capture, SkeletonTracker.process with the frame set before).
  LegContinuityConfig leg_continuity;
  // Turn each person so its shoulder axis runs along x before the forest: must match how
  // the model was trained (its provenance says).
  bool canonical_heading = false;
  // How the half turn of that axis is decided (python/voxmocap/tracking/heading.py says why):
  //   feet:   EstimateHeading's toes-ahead-of-shins cue (models trained with it);
  //   forest: the half turn the forest is surer of (mean largest posterior over every
  //           sign_sample_every-th voxel), for models trained facing -y by the true joints;
  //           with refine_heading the axis is then corrected to the right-to-left axis of
  //           the forest's shoulders and hips on those same voxels.
  enum class HeadingSign { kFeet, kForest };
  HeadingSign heading_sign = HeadingSign::kFeet;
  int sign_sample_every = 24;  // python/voxmocap/tracking/heading.py's turn_by_forest says why 24
  bool refine_heading = true;
  // Passes of that correction: after the first, each turns by the corrected axis and
  // measures again; a correction under refine_heading_stop_deg after the first ends them
  // (python/voxmocap/tracking/heading.py says why). One pass is the single correction.
  int refine_heading_passes = 2;
  double refine_heading_stop_deg = 2.0;
  // The heading's predictions (both half turns and every pass) walk the model's first
  // heading_trees trees only; 0 walks every tree (docs/decisions.md has the figures: 2 of
  // the demo's 3 trees turn as well).
  int heading_trees = 2;
  // Deciding afresh (no earlier heading followed), the forest weighs heading_axes axes spread
  // evenly over a half turn from the shoulder band's, each with both half turns, scored on
  // every heading_axes_sample_every-th voxel: the band's axis is far off when the arms reach
  // across it or the trunk twists, and no choice of half turn mends a wrong axis. The best
  // of them is then refined as above. 1: the band's axis alone. Eight gain on motion of
  // unseen kinds, at several times the turn's cost on the frame sets decided afresh (a
  // person's first), where a wrong axis would start a person off wrong (docs/decisions.md).
  int heading_axes = 8;
  int heading_axes_sample_every = 48;
  // Followed, the forest weighs heading_axes_followed axes: the earlier heading's, scored as
  // without the search (every sign_sample_every-th voxel), and the others spread evenly over
  // a half turn from it, each on its half turn within a quarter turn of the earlier heading
  // (both where square to it), scored on every heading_axes_sample_every-th voxel.
  // Another axis is taken only when its score beats the earlier axis's by heading_switch_margin:
  // a spinning dancer turns further between frame sets than the refinement can follow from the
  // earlier axis, while on a steady person another axis wins only where the scores are noise.
  // 1: the earlier axis alone (docs/decisions.md has the figures).
  int heading_axes_followed = 4;
  double heading_switch_margin = 0.02;
  // A switch further than 45 degrees from the earlier heading must beat it by this much more
  // a degree beyond 45: a person turns by a quarter turn between frame sets only in a spin,
  // while a body bent out of the forest's experience can look surer a quarter turn off.
  double heading_switch_margin_per_deg = 0.001;
  // Following a person's heading over frame sets (Process with `earlier`; the heading rule
  // "forest" only): the forest's choice of half turn flips on frames where both look alike to
  // it (twisted trunks, two views), while a person turns a few degrees between frame sets at
  // 30 Hz. Each frame set's evidence for the half turn that follows the earlier heading (its
  // sign score less the other's) is added to the earlier evidence times heading_evidence_keep;
  // the sum's sign picks the half turn. 0 keeps no evidence (each frame set's half turn is its
  // own); near 1, one doubtful frame no longer flips a person, and a wrong start is undone by
  // the frames after it (docs/decisions.md has the figures). An earlier heading belongs to the
  // person whose pivot is nearest and within heading_follow_radius_m.
  double heading_evidence_keep = 0.7;
  double heading_follow_radius_m = 0.4;
  // Followed, the first axis (the one heading_axes_followed's others are spread from) is the
  // earlier heading's rather than the shoulder band's major axis (EstimateHeading).
  bool heading_axis_from_earlier = true;
  // Learnt corrections from each mean-shift mode to its joint, in the turned frame (only
  // with canonical_heading): joint = mode + turned_joint_constant_m + joint_pull_m * unit(mode of
  // the parent joint - mode) + joint_child_pull_m * unit(mode of the child joint - mode), the
  // pulls 3 x 3 matrices (row-major, nine numbers a joint: how far a mode lies off its joint
  // depends on which way the limb points, not only on how far it reaches); the head's
  // "parent" is the midpoint of the shoulders' modes
  // (python/voxmocap/tracking/joint_corrections.py fits them and says why).
  // Zero leaves a mode as it is. (Plain doubles: {} zeroes them, where Eigen vectors would
  // be left uninitialised.) turned_joint_constant_m holds (x, y, z) a joint.
  std::array<double, 3 * kNumJoints> turned_joint_constant_m{};
  std::array<double, 9 * kNumJoints> joint_pull_m{};
  std::array<double, 9 * kNumJoints> joint_child_pull_m{};
  // What each joint's confidence is mapped to (joints/confidence_calibration.h; the model's
  // provenance "confidence_calibration"); empty leaves mean shift's confidence as it is.
  ConfidenceCalibration confidence_calibration;
  // Keep each person's grid (as the forest saw it) and its full posteriors, for diagnostics;
  // without, the forest computes only the parts that feed joints.
  bool keep_voxels = false;
  // The forest classifies one voxel of each block of this many voxels (x, y, z of the grid
  // it sees) and the block's other voxels take its posteriors (pipeline/voxel_blocks.h);
  // (1, 1, 1) classifies every voxel. Two by two across, three up: a twelfth of the
  // forest's walks, with mAP within a few thousandths of every voxel's, on the held-out and
  // the unseen sets alike; neighbouring voxels of a body mostly share a part, and the
  // forest's labels of single voxels are noisier than a block's (docs/decisions.md).
  std::array<int, 3> classify_block_vox{2, 2, 3};
  // With blocks, mean shift runs on the blocks as well (pipeline/voxel_blocks.h's BlockCells:
  // one cell a block, at its voxels' centroid, weighing its voxels) instead of on every voxel
  // with its block's posteriors: a twelfth of the cells for the same mass
  // (docs/decisions.md has the figures).
  bool joints_from_blocks = true;
  int num_threads = 0;  // the forest's; 0 = every core

  void Validate() const;  // std::invalid_argument naming the field
};

struct PersonSkeleton {
  int person_id = 0;  // the segmentation's label
  std::array<JointEstimate, kNumJoints> joints;  // positions in world metres, NaN when not found
  int64_t num_voxels = 0;                        // occupied voxels carved for the person
  Heading heading;  // the turn from the world to the forest's grid (zero when not turned)
  // How much surer the forest was of that half turn than of the other (sign scores), with
  // the earlier frame sets' evidence followed (PipelineConfig.heading_evidence_keep).
  double heading_evidence = 0.0;
  // With keep_voxels only: the turned carving the forest saw and its posteriors (N x kNumParts).
  std::optional<CarveResult> turned_carving;
  std::vector<float> posteriors;
};

// Wall time of each stage, summed over people where a stage runs per person.
struct StageTimings {
  double segment_ms = 0, carve_ms = 0, turn_ms = 0, classify_ms = 0, joints_ms = 0;
  double total_ms = 0;  // the whole call
};

struct PipelineResult {
  std::vector<PersonSkeleton> skeletons;  // in the segmentation's person order
  StageTimings timings;
};

// A person's heading in an earlier frame set and the evidence for its half turn, which the
// next frame set's half turn follows (PipelineConfig.heading_evidence_keep). The caller says
// which frame set is recent enough (live capture: the last one processed, when under half a
// second old; offline: the frame before in the same sequence).
struct EarlierHeading {
  Heading heading;
  double evidence = 0.0;
};
using EarlierHeadings = std::vector<EarlierHeading>;
// Each turned person's heading and evidence: what the next frame set's Process takes.
EarlierHeadings HeadingsOf(const PipelineResult& result);

// Whether a frame set at timestamp_us follows the headings of one processed at previous_us
// (-1: none yet): only when it comes after it by at most kFollowMaxGapUs. A person turns
// little in half a second; across a longer gap (a frame step, a new sequence, a stall) the
// frame set decides afresh. Live capture and the offline paths (Python) share this rule.
constexpr int64_t kFollowMaxGapUs = 500000;
inline bool FollowsEarlier(int64_t previous_us, int64_t timestamp_us) {
  return previous_us >= 0 && timestamp_us > previous_us && timestamp_us - previous_us <= kFollowMaxGapUs;
}

// The headings handed from one frame set to the next when both are processed at once (live
// capture's pipeline threads): `earlier` is called once, after carving and before the first
// person's turn, and may wait there for the frame set before to settle its headings;
// `settled` is called once with this frame set's headings, after every person's turn and
// before the forest and mean shift, unless Process throws first. Each frame set then follows
// the one before it as if they had run one after another.
// `followed_axes`, when above 0, stands for PipelineConfig::heading_axes_followed in this
// frame set only: live capture's lighter search while it falls behind the sensors.
struct HeadingHandOff {
  std::function<EarlierHeadings()> earlier;
  std::function<void(const EarlierHeadings&)> settled;
  int followed_axes = 0;
};

class SkeletonPipeline {
 public:
  // Throws std::invalid_argument for an invalid rig or config, backgrounds that do not match
  // the sensors (one a sensor, of its image size, in mm), a model of another voxel size or of
  // another part count than the body table's.
  SkeletonPipeline(Rig rig, std::vector<std::vector<uint16_t>> backgrounds_mm,
                   std::shared_ptr<const forest::VoxelForestPredictor> forest, PipelineConfig config);

  // One frame set: a depth view a sensor, in rig order. Throws std::invalid_argument for a
  // wrong number of frames or a wrong image size. Nobody in view: no skeletons. Const and
  // free of shared state, so frame sets may be processed concurrently.
  PipelineResult Process(const std::vector<DepthView>& depths) const;
  // The same with only the sensors marked present (a lost sensor in live capture): the
  // others take no part in segmentation or carving, as if the rig had never had them;
  // their entries in `depths` are not read. At least one sensor must be present.
  PipelineResult Process(const std::vector<DepthView>& depths, const std::vector<bool>& present) const;
  // Either of the above following the headings of an earlier frame set (none: as above).
  PipelineResult Process(const std::vector<DepthView>& depths, const std::vector<bool>& present,
                         const EarlierHeadings& earlier) const;
  // The same with the earlier headings asked for, and this frame set's handed on, while it
  // is processed (HeadingHandOff).
  PipelineResult Process(const std::vector<DepthView>& depths, const std::vector<bool>& present,
                         const HeadingHandOff& hand_off) const;

  const Rig& rig() const { return rig_; }
  const PipelineConfig& config() const { return config_; }
  const std::vector<std::vector<uint16_t>>& backgrounds_mm() const { return backgrounds_mm_; }

 private:
  PipelineResult ProcessSensors(const Rig& rig, const std::vector<DepthView>& depths,
                                const std::vector<DepthView>& backgrounds, const HeadingHandOff& hand_off) const;
  // A person's heading and turned carving (the turn stage), then its joints from them (the
  // forest and mean shift): every person is turned before any is classified, so that the
  // frame set's headings are settled early.
  struct TurnedPerson {
    PersonSkeleton skeleton;  // person_id, num_voxels, heading, heading_evidence
    CarveResult carving;      // turned, where the config turns people
  };
  TurnedPerson TurnPerson(int person_id, CarveResult carved, const EarlierHeadings& earlier, int followed_axes,
                          StageTimings* timings) const;
  PersonSkeleton JointsOfPerson(TurnedPerson person, StageTimings* timings) const;
  // The heading rule "forest": the heading and the grid turned by it, following the person's
  // heading among `earlier` where there is one.
  // The third member is PersonSkeleton::heading_evidence. `followed_axes`: the axes weighed
  // when followed (HeadingHandOff::followed_axes, resolved).
  std::tuple<Heading, CarveResult, double> TurnByForest(const CarveResult& carved, const EarlierHeadings& earlier,
                                                        int followed_axes) const;

  Rig rig_;
  std::vector<std::vector<uint16_t>> backgrounds_mm_;
  std::shared_ptr<const forest::VoxelForestPredictor> forest_;
  forest::ClassSubset joint_parts_;      // the parts that feed a joint
  forest::ClassSubset side_axis_parts_;  // those that feed the shoulders and hips
  PipelineConfig config_;
};

}  // namespace voxmocap
