// OpenNI2 devices and .oni files as sources of frame sets.
//
// Depth is opened as the rig's resolution (640x480 for an Xtion) at the sync frame rate in
// PIXEL_FORMAT_DEPTH_1_MM with mirroring off. OpenNI2 is initialised while any of these
// objects lives (counted), so a program that sets up its drivers' environment first (the
// simulated Xtion's configuration) gets it read at the first use.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "voxmocap/capture/source.h"
#include "voxmocap/core/rig.h"

namespace voxmocap::capture {

struct DeviceInfo {
  std::string uri;
  std::string vendor;
  std::string name;
  std::string serial;  // empty when the device does not tell (or is busy)
  int usb_vendor_id = 0;
  int usb_product_id = 0;
};

// Keeps OpenNI2 initialised for its lifetime; throws std::runtime_error with OpenNI2's
// own message when it cannot start.
class OpenNISession {
 public:
  OpenNISession();
  ~OpenNISession();
  OpenNISession(const OpenNISession&) = delete;
  OpenNISession& operator=(const OpenNISession&) = delete;
};

// Every device OpenNI2 sees, in its enumeration order.
std::vector<DeviceInfo> ListDevices();

// Opens the devices the rig names: a sensor whose `device` is set gets the device with that
// serial or URI (std::invalid_argument naming it when no device has it); the others take
// the remaining devices in enumeration order. The mapping is printed to stderr.
std::unique_ptr<Source> OpenDevices(const Rig& rig, const SourceOptions& options = {});

// Opens one .oni file a rig sensor (paths in rig order) through OpenNI2's file player,
// at options.playback_speed, repeat off. The source finishes at the files' ends.
// Recordings store times from their first frame (0); first_timestamps_us (one a file, or empty for 0)
// puts each file's frames back on its device's clock.
std::unique_ptr<Source> OpenOniFiles(const Rig& rig, const std::vector<std::string>& paths,
                                     const SourceOptions& options = {},
                                     const std::vector<int64_t>& first_timestamps_us = {});

}  // namespace voxmocap::capture
