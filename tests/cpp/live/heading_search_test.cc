// Which frame sets live capture follows with the light heading search: after a skip for a
// hold, the hold doubling while the full search does not keep up and starting again after
// it did.
#include "voxmocap/live/heading_search.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace voxmocap::live {
namespace {

constexpr int64_t kFirst = HeadingSearchGovernor::kFirstHoldSets;

TEST(HeadingSearchGovernor, FullUntilASkipThenLightForAHold) {
  HeadingSearchGovernor g(HeadingSearch::kAdaptive);
  for (int64_t f = 0; f < 1000; f += 7) EXPECT_FALSE(g.Light(f)) << f;
  g.Skipped(1000);
  EXPECT_TRUE(g.Light(1000));
  EXPECT_TRUE(g.Light(1000 + kFirst - 1));
  EXPECT_FALSE(g.Light(1000 + kFirst));
  // A skip while light extends the stretch by a hold, not a doubled one.
  g.Skipped(1050);
  EXPECT_TRUE(g.Light(1050 + kFirst - 1));
  EXPECT_FALSE(g.Light(1050 + kFirst));
}

TEST(HeadingSearchGovernor, TheHoldDoublesWhileTheFullSearchDoesNotKeepUp) {
  HeadingSearchGovernor g(HeadingSearch::kAdaptive);
  int64_t f = 100;
  g.Skipped(f);
  int64_t hold = kFirst;
  for (int round = 0; round < 8; ++round) {
    f += hold + 5;  // full again for 5 sets, then a skip
    ASSERT_FALSE(g.Light(f - 1));
    g.Skipped(f);
    hold = std::min(2 * hold, HeadingSearchGovernor::kMaxHoldSets);
    EXPECT_TRUE(g.Light(f + hold - 1)) << round;
    EXPECT_FALSE(g.Light(f + hold)) << round;
  }
  EXPECT_EQ(hold, HeadingSearchGovernor::kMaxHoldSets);
  // Kept up for a whole hold after the last stretch: the next skip starts from the first hold.
  f += 2 * hold + 1;
  g.Skipped(f);
  EXPECT_TRUE(g.Light(f + kFirst - 1));
  EXPECT_FALSE(g.Light(f + kFirst));
}

TEST(HeadingSearchGovernor, FullAndLightIgnoreSkips) {
  HeadingSearchGovernor full(HeadingSearch::kFull), light(HeadingSearch::kLight);
  for (int64_t f = 0; f < 500; f += 3) {
    full.Skipped(f);
    light.Skipped(f);
    EXPECT_FALSE(full.Light(f));
    EXPECT_TRUE(light.Light(f));
  }
}

TEST(HeadingSearch, ParsedByNameAndRefusedOtherwise) {
  for (HeadingSearch s : {HeadingSearch::kAdaptive, HeadingSearch::kFull, HeadingSearch::kLight}) {
    EXPECT_EQ(ParseHeadingSearch(HeadingSearchName(s)), s);
  }
  try {
    ParseHeadingSearch("fast");
    ADD_FAILURE() << "'fast' was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "heading search: expected adaptive, full or light, got 'fast'");
  }
}

}  // namespace
}  // namespace voxmocap::live
