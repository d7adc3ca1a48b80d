#include "voxmocap/capture/dataset_source.h"

#include "voxmocap/core/check.h"
#include "voxmocap/io/dataset_folder.h"
#include "voxmocap/io/png_io.h"

namespace voxmocap::capture {

namespace {

class DatasetReader : public SensorReader {
 public:
  DatasetReader(int sensor, const Sensor& rig_sensor, std::vector<std::string> paths, std::vector<int64_t> stamps,
                std::string folder)
      : sensor_(sensor), rig_sensor_(rig_sensor), paths_(std::move(paths)), stamps_(std::move(stamps)),
        folder_(std::move(folder)) {}

  SensorBinding binding() const override { return {rig_sensor_.name, folder_, "", "dataset"}; }

  void Run(Source& source) override {
    const int w = rig_sensor_.intrinsics.width, h = rig_sensor_.intrinsics.height;
    for (size_t f = 0; f < paths_.size() && !source.stopping(); ++f) {
      Image<uint16_t> image;
      try {
        image = ReadPng16(paths_[f]);
      } catch (const std::exception& e) {
        source.ReportError(sensor_, e.what());
        source.CountCorrupt(sensor_);
        continue;
      }
      if (image.width != w || image.height != h) {
        source.ReportError(sensor_, paths_[f] + ": image size differs from the rig's");
        source.CountCorrupt(sensor_);
        continue;
      }
      CapturedFrame frame;
      frame.sensor = sensor_;
      frame.device_timestamp_us = stamps_[f];
      frame.timestamp_us = stamps_[f] + rig_sensor_.time_offset_us;
      frame.frame_index = static_cast<int>(f) + 1;
      frame.width = w;
      frame.height = h;
      frame.depth_mm = std::move(image.pixels);
      if (!source.Deliver(std::move(frame))) return;
    }
    source.MarkFinished(sensor_, "end of dataset (" + std::to_string(paths_.size()) + " frames)");
  }

 private:
  const int sensor_;
  const Sensor rig_sensor_;
  const std::vector<std::string> paths_;
  const std::vector<int64_t> stamps_;
  const std::string folder_;
};

}  // namespace

std::unique_ptr<Source> OpenDataset(const std::string& folder, const std::string& sequence,
                                    const SourceOptions& options) {
  const DatasetFolder dataset = DatasetFolder::Open(folder);
  const DatasetSequenceEntry& seq = dataset.Sequence(sequence);
  const auto stamps = dataset.SensorTimestampsUs(seq.name);
  SourceOptions o = options;
  o.drop_oldest = false;
  o.sync.frame_rate_hz = dataset.frame_rate_hz;
  std::vector<std::unique_ptr<SensorReader>> readers;
  for (size_t s = 0; s < dataset.sensors.size(); ++s) {
    std::vector<std::string> paths;
    for (int f = 0; f < seq.num_frames; ++f) paths.push_back(dataset.DepthPath(seq.name, static_cast<int>(s), f));
    readers.push_back(std::make_unique<DatasetReader>(static_cast<int>(s), dataset.rig.sensors[s], std::move(paths),
                                                      stamps[s], folder));
  }
  return std::make_unique<Source>(dataset.rig, std::move(readers), o, "dataset " + folder + " / " + seq.name);
}

}  // namespace voxmocap::capture
