// voxmocap-capture: depth streams in, skeletons out, live. See --help, and the README's
// "Capture" section for the line format and the route from new sensors to skeletons.
#include <malloc.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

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
    "                        [--pipeline-workers N] [--heading-search adaptive|full|light]\n"
    "                        [--status-interval MS] [--quiet] [--summary-json FILE]\n"
    "                        [--rerun | --save FILE.rrd] [--view-every N]\n"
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
    "  --threads N            each pipeline thread's threads (default: every core)\n"
    "  --pipeline-workers N   pipeline threads: when one falls behind the sensors, the next frame\n"
    "                         set starts beside it on the cores it leaves idle (default 2)\n"
    "  --heading-search S     how a person's heading is searched from the frame set before: 'full'\n"
    "                         weighs the model's axes (a spinning dancer is followed), 'light' the\n"
    "                         earlier axis alone (a few ms a frame set cheaper), 'adaptive' full\n"
    "                         unless frame sets are being skipped, then light for a few seconds\n"
    "                         (default)\n"
    "  --status-interval MS   the status line's period (default 1000)\n"
    "  --quiet                no status line (the summary is still printed)\n"
    "  --summary-json FILE    write the run's summary as JSON\n"
    "  --rerun                show depth clouds, voxels by part and skeletons live in a rerun viewer\n"
    "  --save FILE.rrd        write what --rerun would show into a .rrd file (headless)\n"
    "  --view-every N         with --rerun or --save: depth clouds and voxels of every Nth frame set\n"
    "                         (skeletons: every one)\n"
    "  The viewer is rerun's Python SDK (pip 'voxmocap[viewer]'): with --rerun or --save this program\n"
    "  hands the whole command to 'python -m voxmocap capture', which runs the same capture loop\n"
    "  (VOXMOCAP_PYTHON names the interpreter; default: the one voxmocap was installed with).\n"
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

// The interpreter that runs `voxmocap capture` for the viewer: VOXMOCAP_PYTHON, else the one
// the package was built for (pip's build defines it), else python3 on PATH.
std::string ViewerPython() {
  if (const char* env = std::getenv("VOXMOCAP_PYTHON"); env != nullptr && *env != '\0') return env;
#ifdef VOXMOCAP_PYTHON_EXECUTABLE
  if (access(VOXMOCAP_PYTHON_EXECUTABLE, X_OK) == 0) return VOXMOCAP_PYTHON_EXECUTABLE;
#endif
  return "python3";
}

// rerun has no C++ SDK in Debian, and its Python SDK already draws this loop's frame sets
// (voxmocap.viewer.live): the viewer runs there, in `voxmocap capture`, which takes the same
// options and drives the same C++ capture session through the bindings.
[[noreturn]] void RunWithViewer(int argc, char** argv) {
  const std::string python = ViewerPython();
  std::vector<std::string> args = {python, "-m", "voxmocap", "capture"};
  for (int i = 1; i < argc; ++i) args.emplace_back(argv[i]);
  std::vector<char*> c_args;
  for (std::string& a : args) c_args.push_back(a.data());
  c_args.push_back(nullptr);
  execvp(python.c_str(), c_args.data());
  std::fprintf(stderr,
               "voxmocap-capture: error: --rerun and --save run the viewer through Python, and '%s' could "
               "not be started (%s); install the package (pip install 'voxmocap[viewer]') or set "
               "VOXMOCAP_PYTHON to its interpreter\n",
               python.c_str(), std::strerror(errno));
  std::exit(1);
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
  bool viewer = false, rerun_given = false, save_given = false, view_every_given = false;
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
    } else if (a == "--pipeline-workers") {
      o.loop.pipeline_workers = static_cast<int>(ParseInteger(a, value()));
    } else if (a == "--heading-search") {
      const std::string v = value();
      try {
        o.loop.heading_search = voxmocap::live::ParseHeadingSearch(v);
      } catch (const std::invalid_argument& e) {
        UsageError(std::string("--heading-search: ") + e.what());
      }
    } else if (a == "--status-interval") {
      o.loop.status_interval_ms = static_cast<int>(ParseInteger(a, value()));
    } else if (a == "--quiet") {
      quiet = true;
    } else if (a == "--summary-json") {
      summary_json = value();
    } else if (a == "--rerun") {
      viewer = rerun_given = true;
    } else if (a == "--save" || a == "--save-rrd") {
      if (value().empty()) UsageError(a + " needs a file name");
      viewer = save_given = true;
    } else if (a == "--view-every") {
      if (ParseInteger(a, value()) < 1) UsageError("--view-every must be at least 1");
      view_every_given = true;
    } else {
      UsageError("unknown argument '" + a + "'");
    }
  }
  if (o.model_path.empty()) UsageError("--model is required");
  if (realtime_given && fast_given) UsageError("--realtime and --as-fast-as-possible exclude each other");
  if (rerun_given && save_given) UsageError("--rerun and --save exclude each other");
  if (view_every_given && !viewer) UsageError("--view-every needs --rerun or --save");
  if (viewer) RunWithViewer(argc, argv);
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
