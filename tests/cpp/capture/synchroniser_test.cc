// The synchroniser's policies on frames made up here (no device): each counter and each
// decision of synchroniser.h, with exact expectations.
#include "voxmocap/capture/synchroniser.h"

#include <gtest/gtest.h>

namespace voxmocap::capture {
namespace {

CapturedFrame Frame(int sensor, int64_t t) {
  CapturedFrame f;
  f.sensor = sensor;
  f.timestamp_us = f.device_timestamp_us = t;
  return f;
}

SyncConfig Config() {
  SyncConfig c;
  c.frame_rate_hz = 30;  // tolerance 16667 us, wait 66667 us
  return c;
}

TEST(Synchroniser, GroupsFramesWithinToleranceInOrder) {
  Synchroniser sync(3, Config());
  EXPECT_EQ(sync.config().Tolerance(), 16667);
  for (int f = 0; f < 3; ++f) {
    for (int s = 0; s < 3; ++s) sync.Push(Frame(s, f * 33333 + 2000 * s), 0);
  }
  for (int f = 0; f < 3; ++f) {
    auto set = sync.Pop(0);
    ASSERT_TRUE(set);
    EXPECT_EQ(set->index, f);
    EXPECT_TRUE(set->complete());
    EXPECT_EQ(set->timestamp_us, f * 33333);
    EXPECT_EQ(set->spread_us, 4000);
  }
  EXPECT_FALSE(sync.Pop(0));
  for (int s = 0; s < 3; ++s) EXPECT_EQ(sync.counters()[s].delivered, 3);
}

TEST(Synchroniser, WaitsForALiveSensorThenGoesWithoutIt) {
  Synchroniser sync(2, Config());
  sync.Push(Frame(0, 0), 1000);
  EXPECT_FALSE(sync.Pop(1000));               // sensor 1 may still deliver
  EXPECT_EQ(sync.Deadline(), 1000 + 66667);
  EXPECT_FALSE(sync.Pop(1000 + 66666));
  auto set = sync.Pop(1000 + 66667);
  ASSERT_TRUE(set);
  EXPECT_EQ(set->present, (std::vector<bool>{true, false}));
  EXPECT_EQ(sync.counters()[1].missing, 1);
  // Its frame of that time, arriving now, is late.
  sync.Push(Frame(1, 100), 70000);
  EXPECT_EQ(sync.counters()[1].late, 1);
  EXPECT_EQ(sync.queued(1), 0);
}

TEST(Synchroniser, AnEarlyFrameIsHeldForItsOwnSet) {
  Synchroniser sync(2, Config());
  sync.Push(Frame(0, 0), 0);
  sync.Push(Frame(1, 33333), 0);  // sensor 1 skipped frame 0
  auto first = sync.Pop(0);       // no waiting: sensor 1's next frame is beyond the window
  ASSERT_TRUE(first);
  EXPECT_EQ(first->present, (std::vector<bool>{true, false}));
  EXPECT_EQ(sync.counters()[1].early, 1);
  EXPECT_EQ(sync.counters()[1].missing, 1);
  sync.Push(Frame(0, 33340), 0);
  auto second = sync.Pop(0);
  ASSERT_TRUE(second);
  EXPECT_TRUE(second->complete());
  EXPECT_EQ(second->frames[1].timestamp_us, 33333);
}

TEST(Synchroniser, DropsDuplicatesAndCountsLostSensorsApart) {
  Synchroniser sync(2, Config());
  sync.Push(Frame(0, 0), 0);
  sync.Push(Frame(0, 0), 0);       // repeated timestamp
  sync.Push(Frame(0, -5), 0);      // going back in time
  EXPECT_EQ(sync.counters()[0].duplicate, 2);
  sync.SetState(1, SensorState::kLost);
  auto set = sync.Pop(0);          // a lost sensor is not waited for
  ASSERT_TRUE(set);
  EXPECT_EQ(set->num_present(), 1);
  EXPECT_EQ(sync.counters()[1].absent_lost, 1);
  EXPECT_EQ(sync.counters()[1].missing, 0);
  EXPECT_FALSE(sync.Exhausted());
  sync.SetState(0, SensorState::kFinished);
  sync.SetState(1, SensorState::kFinished);
  EXPECT_TRUE(sync.Exhausted());
}

TEST(Synchroniser, ASecondFrameOfOneSensorInOneWindowIsLate) {
  Synchroniser sync(2, Config());
  sync.Push(Frame(0, 0), 0);
  sync.Push(Frame(0, 10000), 0);   // within the same window
  sync.Push(Frame(1, 1000), 0);
  auto set = sync.Pop(0);
  ASSERT_TRUE(set);
  EXPECT_TRUE(set->complete());
  EXPECT_EQ(sync.counters()[0].late, 1);
  EXPECT_EQ(sync.queued(0), 0);
}

TEST(Synchroniser, RefusesBadSettings) {
  SyncConfig c = Config();
  c.frame_rate_hz = 0;
  EXPECT_THROW(Synchroniser(2, c), std::invalid_argument);
  EXPECT_THROW(Synchroniser(0, Config()), std::invalid_argument);
  Synchroniser sync(1, Config());
  EXPECT_THROW(sync.Push(Frame(3, 0), 0), std::invalid_argument);
}

}  // namespace
}  // namespace voxmocap::capture

namespace voxmocap::capture {
namespace {

TEST(Synchroniser, APatientSensorIsWaitedForUntilLost) {
  Synchroniser sync(2, Config());
  sync.SetPatient(1, true);
  sync.Push(Frame(0, 0), 0);
  EXPECT_FALSE(sync.Pop(10'000'000));  // its frame surely comes: no deadline
  EXPECT_EQ(sync.Deadline(), -1);
  sync.SetState(1, SensorState::kLost);
  auto set = sync.Pop(10'000'000);
  ASSERT_TRUE(set);
  EXPECT_EQ(set->num_present(), 1);
}

}  // namespace
}  // namespace voxmocap::capture
