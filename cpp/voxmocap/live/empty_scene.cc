#include "voxmocap/live/empty_scene.h"

#include <stdexcept>

#include "voxmocap/core/check.h"
#include "voxmocap/io/dataset_folder.h"
#include "voxmocap/io/png_io.h"
#include "voxmocap/segment/background_model.h"

namespace voxmocap::live {

namespace {

// For each rig sensor, its index among `names`; throws naming the first one missing.
std::vector<int> MatchSensors(const Rig& rig, const std::vector<std::string>& names, const std::string& where) {
  std::vector<int> out;
  for (const Sensor& s : rig.sensors) {
    int found = -1;
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == s.name) found = static_cast<int>(i);
    }
    VOXMOCAP_CHECK(found >= 0, where << " has no sensor '" << s.name << "' of the rig");
    out.push_back(found);
  }
  return out;
}

Backgrounds Finish(std::vector<BackgroundModel>& models) {
  Backgrounds out;
  for (BackgroundModel& m : models) {
    m.Finalize(kBackgroundValidFraction);
    out.push_back(m.depth_mm());
  }
  return out;
}

}  // namespace

Backgrounds BackgroundsOfDataset(const std::string& folder, const Rig& rig) {
  const DatasetFolder d = DatasetFolder::Open(folder);
  VOXMOCAP_CHECK(d.background_frames > 0, folder << ": the dataset has no background frames (the empty scene)");
  const std::vector<int> index = MatchSensors(rig, d.sensors, folder);
  std::vector<BackgroundModel> models;
  for (size_t s = 0; s < rig.sensors.size(); ++s) {
    const Intrinsics& k = rig.sensors[s].intrinsics;
    models.emplace_back(k.width, k.height);
    const int frames = std::min(d.background_frames, BackgroundModel::kMaxFrames);
    for (int f = 0; f < frames; ++f) {
      const Image<uint16_t> img = ReadPng16(d.BackgroundPath(index[s], f), k.width, k.height);
      models.back().Add({img.pixels.data(), img.width, img.height});
    }
  }
  return Finish(models);
}

Backgrounds LearnBackgrounds(capture::Source& source, const Rig& rig, int frame_sets,
                             const std::function<bool()>& stop) {
  VOXMOCAP_CHECK(frame_sets >= 1 && frame_sets <= BackgroundModel::kMaxFrames,
                 "background: the empty scene needs 1 to " << BackgroundModel::kMaxFrames << " frame sets, got "
                                                           << frame_sets);
  std::vector<std::string> names;
  for (const Sensor& s : source.rig().sensors) names.push_back(s.name);
  const std::vector<int> index = MatchSensors(rig, names, source.description());
  std::vector<BackgroundModel> models;
  for (const Sensor& s : rig.sensors) models.emplace_back(s.intrinsics.width, s.intrinsics.height);
  int learnt = 0;
  while (learnt < frame_sets) {
    if (stop && stop()) throw std::runtime_error("stopped while learning the empty scene");
    std::optional<capture::FrameSet> set = source.Next(100);
    if (!set) {
      if (source.finished()) {
        throw std::runtime_error(source.description() + " ended after " + std::to_string(learnt) + " of the " +
                                 std::to_string(frame_sets) + " frame sets of the empty scene");
      }
      continue;
    }
    if (!set->complete()) continue;  // every sensor learns from the same moments
    for (size_t s = 0; s < rig.sensors.size(); ++s) {
      const capture::CapturedFrame& f = set->frames[index[s]];
      models[s].Add({f.depth_mm.data(), f.width, f.height});
    }
    ++learnt;
  }
  return Finish(models);
}

}  // namespace voxmocap::live
