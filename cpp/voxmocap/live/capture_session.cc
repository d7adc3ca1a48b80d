#include "voxmocap/live/capture_session.h"

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

#include "voxmocap/capture/dataset_source.h"
#include "voxmocap/capture/openni_source.h"
#include "voxmocap/core/check.h"
#include "voxmocap/forest/model_io.h"
#include "voxmocap/live/empty_scene.h"
#include "voxmocap/pipeline/model_settings.h"
#include "voxmocap/segment/background_model.h"

namespace voxmocap::live {

namespace {

bool IsFile(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

bool IsFolder(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

enum class FolderKind { kDataset, kRecording };

FolderKind KindOf(const std::string& folder, const std::string& what) {
  VOXMOCAP_CHECK(IsFolder(folder), what << " '" << folder << "': no such folder (expected 'devices', a recording "
                                           "folder or a dataset folder)");
  if (IsFile(folder + "/recording.json")) return FolderKind::kRecording;
  if (IsFile(folder + "/dataset.json")) return FolderKind::kDataset;
  VOXMOCAP_CHECK(false, what << " '" << folder << "': neither a recording (recording.json) nor a dataset (dataset.json)");
  return FolderKind::kDataset;
}

// A whole positive number of frame sets, or 0 when `text` is not one (then it names a folder).
int FrameSetCount(const std::string& text) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) return 0;
  VOXMOCAP_CHECK(text.size() <= 4 && std::atoi(text.c_str()) >= 1 && std::atoi(text.c_str()) <= BackgroundModel::kMaxFrames,
                 "--background " << text << ": the empty scene is learnt from 1 to " << BackgroundModel::kMaxFrames
                                 << " frame sets");
  return std::atoi(text.c_str());
}

Backgrounds BackgroundsOfRecording(const std::string& folder, const Rig& rig, const std::function<bool()>& stop) {
  const capture::RecordingInfo info = capture::RecordingInfo::Load(folder);
  int64_t frames = BackgroundModel::kMaxFrames;
  for (const capture::RecordingSensor& s : info.sensors) frames = std::min(frames, s.frames);
  VOXMOCAP_CHECK(frames >= 1, folder << ": the recording holds no frames of the empty scene");
  capture::SourceOptions o;
  o.playback_speed = -1;  // every frame, as fast as read
  std::unique_ptr<capture::Source> source = capture::OpenRecording(folder, o);
  // A frame or two may not pair up into complete sets: learn from what does.
  Backgrounds b;
  int want = static_cast<int>(frames);
  while (true) {
    try {
      b = LearnBackgrounds(*source, rig, want, stop);
      break;
    } catch (const std::runtime_error&) {
      if (want <= 1 || (stop && stop())) throw;
      want = std::max(1, want * 3 / 4);
      source = capture::OpenRecording(folder, o);
    }
  }
  return b;
}

}  // namespace

CaptureSession::CaptureSession(CaptureSessionOptions options, const std::function<void(const std::string&)>& log,
                               const std::function<bool()>& stop)
    : options_(std::move(options)) {
  auto say = [&](const std::string& s) {
    if (log) log(s);
  };
  CaptureSessionOptions& o = options_;
  o.loop.Validate();

  // The model first: a wrong or damaged file is refused before any sensor is opened.
  VOXMOCAP_CHECK(!o.model_path.empty(), "--model: a model file is needed (voxmocap train, or the demo's model.vxf)");
  const forest::Forest model = forest::LoadForest(o.model_path);
  PipelineConfig base;
  base.num_threads = o.threads;
  base.keep_voxels = o.keep_voxels;
  PipelineConfig config;
  try {
    config = PipelineConfigOfModel(model, base);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(o.model_path + ": " + e.what());
  }
  if (o.voxel_size_m != 0) {
    VOXMOCAP_CHECK(std::abs(o.voxel_size_m - model.voxel_size_m) <= 1e-9,
                   o.model_path << ": the model was trained on " << model.voxel_size_m * 100 << " cm voxels, capture asks for "
                                << o.voxel_size_m * 100 << " cm: train a model for that grid or leave --voxel-size out");
  }
  std::shared_ptr<const forest::VoxelForestPredictor> predictor;
  try {
    predictor = std::make_shared<const forest::VoxelForestPredictor>(model);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(o.model_path + ": not a voxel model the fused pipeline can run (" + e.what() + ")");
  }

  // The source.
  std::optional<Rig> rig;
  if (!o.rig_path.empty()) rig = Rig::Load(o.rig_path);
  capture::SourceOptions so = o.source_options;
  const bool devices = o.source == "devices";
  std::optional<FolderKind> kind;
  if (!devices) kind = KindOf(o.source, "--source");
  VOXMOCAP_CHECK(o.record_folder.empty() || devices,
                 "--record records the devices' streams; a recording or dataset folder is already on disk");
  o.loop.process_every_frame_set = !o.realtime;
  o.loop.pace_by_timestamps = false;
  // The empty scene from the sensors themselves, or from a folder.
  const int background_sets = FrameSetCount(o.background);
  const bool learn_live = background_sets > 0 || (o.background.empty() && kind != FolderKind::kDataset);
  if (devices) {
    VOXMOCAP_CHECK(rig.has_value(), "--rig: a rig.json is needed to open devices (which sensor is where)");
    // Live devices keep their own pace; as fast as possible asks devices that can (the
    // simulated Xtion, .oni players) for one frame a read, so that none is lost.
    so.playback_speed = o.realtime ? std::nan("") : -1.0;
  }
  // Held until the recorders are attached, so that the recording starts at the first frame;
  // and, when the empty scene comes from a folder, until capture asks for the first frame
  // set, so that none goes stale while the scene loads (they would be skipped at the start).
  so.paused = !o.record_folder.empty() || !learn_live;
  if (devices) {
    source_ = capture::OpenDevices(*rig, so);
  } else if (*kind == FolderKind::kRecording) {
    so.playback_speed = o.realtime ? 1.0 : -1.0;
    source_ = capture::OpenRecording(o.source, so);
  } else {
    source_ = capture::OpenDataset(o.source, o.sequence, so);
    o.loop.pace_by_timestamps = o.realtime;
  }
  if (!rig) rig = source_->rig();
  std::ostringstream mapping;
  mapping << "source: " << source_->description();
  for (const capture::SensorBinding& b : source_->bindings()) {
    mapping << "\n  " << b.sensor << " <- " << b.uri << (b.serial.empty() ? "" : " (serial " + b.serial + ")") << " ["
            << b.how << "]";
  }
  say(mapping.str());

  // Recording starts before the empty scene is learnt, so that a replay can learn it too.
  if (!o.record_folder.empty()) {
    recording_ = std::make_unique<capture::Recording>(*source_, o.record_folder);
    say("recording the raw streams into " + o.record_folder);
  }
  if (learn_live || recording_) source_->Start();

  Backgrounds backgrounds;
  if (learn_live) {
    const int n = background_sets > 0 ? background_sets : kDefaultBackgroundFrameSets;
    say("learning the empty scene from the first " + std::to_string(n) + " frame sets: keep the capture volume empty");
    backgrounds = LearnBackgrounds(*source_, *rig, n, stop);
  } else {
    const std::string folder = o.background.empty() ? o.source : o.background;
    if (KindOf(folder, "--background") == FolderKind::kDataset) {
      backgrounds = BackgroundsOfDataset(folder, *rig);
    } else {
      backgrounds = BackgroundsOfRecording(folder, *rig, stop);
    }
    say("empty scene: " + folder);
  }

  pipeline_ = std::make_shared<const SkeletonPipeline>(*rig, std::move(backgrounds), predictor, config);
  loop_ = std::make_unique<LiveCapture>(*source_, pipeline_, o.loop);
}

CaptureSession::~CaptureSession() {
  if (recording_) recording_->Stop();
  if (source_) source_->Close();
}

LiveSummary CaptureSession::Run(const std::function<bool()>& stop,
                                const std::function<void(const LiveStatus&)>& on_status) {
  LiveSummary summary = loop_->Run(stop, on_status);
  if (recording_) {
    recording_info_ = recording_->Stop();
    recording_done_ = true;
  }
  source_->Close();
  return summary;
}

}  // namespace voxmocap::live
