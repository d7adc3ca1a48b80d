// How much of the followed heading search live capture runs (PipelineConfig::
// heading_axes_followed): the full search costs a few ms a frame set, which a CPU near the
// sensors' period cannot spare, so while frame sets are being skipped the followed frame
// sets weigh the earlier heading's axis alone (a spinning dancer is then followed less
// well, while every set skipped loses a whole skeleton).
#pragma once

#include <cstdint>
#include <string>

namespace voxmocap::live {

enum class HeadingSearch {
  kAdaptive,  // the model's search, the earlier axis alone while the pipeline falls behind
  kFull,      // always the model's search
  kLight,     // always the earlier axis alone
};

// "adaptive", "full", "light"; std::invalid_argument naming the choices otherwise.
HeadingSearch ParseHeadingSearch(const std::string& text);
const char* HeadingSearchName(HeadingSearch search);

// Counted in frame sets formed, so that the same skips give the same choices. A skip makes
// the next `hold` sets light; a skip within one hold after a light stretch ended (the full
// search did not keep up again) doubles the hold, up to kMaxHoldSets; a skip after a whole
// hold of keeping up starts again from kFirstHoldSets. Not thread-safe (live capture holds
// its frame-set lock).
class HeadingSearchGovernor {
 public:
  static constexpr int64_t kFirstHoldSets = 90;   // 3 s at 30 Hz
  static constexpr int64_t kMaxHoldSets = 1800;   // 1 min at 30 Hz

  explicit HeadingSearchGovernor(HeadingSearch search) : search_(search) {}

  // A frame set was skipped when `formed` sets had been formed.
  void Skipped(int64_t formed);
  // Whether a set taken when `formed` sets had been formed runs the light search.
  bool Light(int64_t formed) const;

  HeadingSearch search() const { return search_; }

 private:
  HeadingSearch search_;
  int64_t hold_ = kFirstHoldSets;
  int64_t light_until_ = -1;  // sets formed before this are light (after a skip)
};

}  // namespace voxmocap::live
