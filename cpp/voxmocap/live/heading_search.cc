#include "voxmocap/live/heading_search.h"

#include <algorithm>
#include <stdexcept>

namespace voxmocap::live {

HeadingSearch ParseHeadingSearch(const std::string& text) {
  if (text == "adaptive") return HeadingSearch::kAdaptive;
  if (text == "full") return HeadingSearch::kFull;
  if (text == "light") return HeadingSearch::kLight;
  throw std::invalid_argument("heading search: expected adaptive, full or light, got '" + text + "'");
}

const char* HeadingSearchName(HeadingSearch search) {
  switch (search) {
    case HeadingSearch::kAdaptive:
      return "adaptive";
    case HeadingSearch::kFull:
      return "full";
    case HeadingSearch::kLight:
      return "light";
  }
  return "?";
}

void HeadingSearchGovernor::Skipped(int64_t formed) {
  if (light_until_ >= 0) {
    if (formed < light_until_ + hold_) {
      // Still light, or full again for less than a hold: the full search does not keep up.
      if (formed >= light_until_) hold_ = std::min(2 * hold_, kMaxHoldSets);
    } else {
      hold_ = kFirstHoldSets;
    }
  }
  light_until_ = std::max(light_until_, formed + hold_);
}

bool HeadingSearchGovernor::Light(int64_t formed) const {
  switch (search_) {
    case HeadingSearch::kFull:
      return false;
    case HeadingSearch::kLight:
      return true;
    case HeadingSearch::kAdaptive:
      return formed < light_until_;
  }
  return false;
}

}  // namespace voxmocap::live
