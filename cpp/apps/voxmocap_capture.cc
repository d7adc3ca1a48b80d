// voxmocap-capture: depth streams in, skeletons out, live. See --help, and the README's
// "Capture" section for the line format and the route from new sensors to skeletons.
#include <malloc.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "voxmocap/live/capture_session.h"
#include "voxmocap/live/summary_json.h"

namespace {

volatile std::sig_atomic_t g_stop_signal = 0;

void OnStopSignal(int signal) {
  if (g_stop_signal != 0) {
    // A second Ctrl-C: the user wants out now, files or not.
    std::signal(signal, SIG_DFL);
    std::raise(signal);
  }
  g_stop_signal = signal;
}

constexpr char kUsage[] =
    "usage: voxmocap-capture --model MODEL.vxf [--rig RIG.json] [--source devices|RECORDING_DIR|DATASET_DIR]\n"
    "                        [--sequence NAME] [--background N_FRAME_SETS|DIR] [--record DIR]\n"
    "                        [--out SKELETONS.jsonl|-] [--udp HOST:PORT] [--seconds N] [--frames N]\n"
    "                        [--realtime | --as-fast-as-possible] [--voxel-size M] [--threads N]\n"
    "                        [--status-interval MS] [--quiet] [--summary-json FILE]\n"
    "\n"
    "Turns synchronised depth frame sets into skeletons: one JSON line a frame set (timestamp, sensors\n"
    "present, every person's 13 joints in world metres with a confidence).\n"
    "\n"
    "  --model FILE           a voxel model (voxmocap train; the demo writes one)\n"
    "  --rig FILE             the rig (sensors, intrinsics, poses); needed for devices, else the\n"
    "                         folder's own rig.json unless given (a newer calibration)\n"
    "  --source S             'devices' (OpenNI2, default), a recording folder or a dataset folder\n"
    "  --sequence NAME        a dataset's sequence (default: its first)\n"
    "  --background B         the empty scene: N frame sets learnt at the start (keep the room empty),\n"
    "                         or a recording or dataset folder of the empty room (default: a dataset's\n"
    "                         own background frames, else 30 frame sets)\n"
    "  --record DIR           also record the devices' raw streams into .oni files\n"
    "  --out FILE             JSON Lines output, '-' for standard output (default: skeletons.jsonl\n"
    "                         unless --udp is given)\n"
    "  --udp HOST:PORT        also send each line as one UDP datagram there\n"
    "  --seconds N            stop after N seconds (default: at the source's end, or Ctrl-C)\n"
    "  --frames N             stop after N frame sets\n"
    "  --realtime             the sensors' pace; frame sets the pipeline has no time for are skipped\n"
    "                         (default; a dataset folder is played at its timestamps' pace)\n"
    "  --as-fast-as-possible  every frame set processed: recordings, folders and the simulated\n"
    "                         sensors wait for the pipeline\n"
    "  --voxel-size M         the grid to carve, which must be the model's (default: the model's)\n"
    "  --threads N            the forest's threads (default: every core)\n"
    "  --status-interval MS   the status line's period (default 1000)\n"
    "  --quiet                no status line (the summary is still printed)\n"
    "  --summary-json FILE    write the run's summary as JSON\n"
    "\n"
    "Ctrl-C or SIGTERM stops cleanly: every file is closed whole and the exit status is 0.\n";

[[noreturn]] void UsageError(const std::string& message) {
  std::fprintf(stderr, "%svoxmocap-capture: error: %s\n", kUsage, message.c_str());
  std::exit(2);
}

double ParseNumber(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0') UsageError(flag + ": expected a number, got '" + text + "'");
  return v;
}

long ParseInteger(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const long v = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0') UsageError(flag + ": expected a whole number, got '" + text + "'");
  return v;
}

}  // namespace

int main(int argc, char** argv) {
  // Each frame set allocates a few MB of results (grids, images): served from the heap, which
  // reuses them, rather than as fresh mmap pages each time (as the Python module does).
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  using voxmocap::live::CaptureSession;
  using voxmocap::live::CaptureSessionOptions;
  CaptureSessionOptions o;
  bool quiet = false, realtime_given = false, fast_given = false, out_given = false;
  std::string summary_json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) UsageError(a + " needs a value");
      return argv[++i];
    };
    if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (a == "--model") {
      o.model_path = value();
    } else if (a == "--rig") {
      o.rig_path = value();
    } else if (a == "--source") {
      o.source = value();
    } else if (a == "--sequence") {
      o.sequence = value();
    } else if (a == "--background") {
      o.background = value();
    } else if (a == "--record") {
      o.record_folder = value();
    } else if (a == "--out") {
      o.loop.out_path = value();
      out_given = true;
    } else if (a == "--udp") {
      o.loop.udp = value();
    } else if (a == "--seconds") {
      o.loop.seconds = ParseNumber(a, value());
    } else if (a == "--frames") {
      o.loop.max_frame_sets = ParseInteger(a, value());
    } else if (a == "--realtime") {
      realtime_given = true;
    } else if (a == "--as-fast-as-possible") {
      fast_given = true;
    } else if (a == "--voxel-size") {
      o.voxel_size_m = ParseNumber(a, value());
    } else if (a == "--threads") {
      o.threads = static_cast<int>(ParseInteger(a, value()));
    } else if (a == "--status-interval") {
      o.loop.status_interval_ms = static_cast<int>(ParseInteger(a, value()));
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--summary-json") {
      summary_json = value();
    } else {
      UsageError("unknown argument '" + a + "'");
    }
  }
  if (o.model_path.empty()) UsageError("--model is required");
  if (realtime_given && fast_given) UsageError("--realtime and --as-fast-as-possible exclude each other");
  o.realtime = !fast_given;
  if (!out_given && o.loop.udp.empty()) o.loop.out_path = "skeletons.jsonl";

  std::signal(SIGINT, OnStopSignal);
  std::signal(SIGTERM, OnStopSignal);
  std::signal(SIGPIPE, SIG_IGN);  // a closed pipe on --out - is a failed write, not death
  auto stop = [] { return g_stop_signal != 0; };
  auto log = [](const std::string& s) { std::fprintf(stderr, "%s\n", s.c_str()); };

  try {
    CaptureSession session(o, log, stop);
    if (!o.loop.out_path.empty()) log("skeletons -> " + o.loop.out_path);
    if (!o.loop.udp.empty()) log("skeletons -> udp://" + o.loop.udp);
    const bool tty = isatty(STDERR_FILENO) != 0;
    auto on_status = [&](const voxmocap::live::LiveStatus& st) {
      for (const std::string& w : st.warnings) std::fprintf(stderr, "%swarning: %s\n", tty ? "\n" : "", w.c_str());
      if (quiet) return;
      const std::string line = voxmocap::live::FormatStatusLine(st);
      std::fprintf(stderr, tty ? "\r%s\033[K" : "%s\n", line.c_str());
      std::fflush(stderr);
    };
    const voxmocap::live::LiveSummary summary = session.Run(stop, on_status);
    if (tty && !quiet) std::fputc('\n', stderr);
    std::fputs(voxmocap::live::FormatSummary(summary).c_str(), stderr);
    if (session.recording() != nullptr) {
      std::fprintf(stderr, "recording: %s (complete)\n", o.record_folder.c_str());
    }
    if (!summary_json.empty()) {
      std::ofstream out(summary_json);
      out << voxmocap::live::SummaryToJson(summary) << "\n";
      if (!out.good()) std::fprintf(stderr, "voxmocap-capture: error: cannot write %s\n", summary_json.c_str());
    }
    return summary.stop_reason == "outputs failed" ? 1 : 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "voxmocap-capture: error: %s\n", e.what());
    return 1;
  }
}
