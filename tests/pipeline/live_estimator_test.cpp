// LiveEstimator: heft live's loop without its I/O. Its session is the plain session fed the same
// samples; it schedules reports and checkpoints in stream time from the first sample; after a resume
// it skips the samples the checkpoint holds; with compensation it gives each conditioned sample's
// contact wrench once an estimate is set, and that contact is the payload compensator's.
#include "heft/pipeline/live_estimator.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "heft/io/csv_log.hpp"
#include "heft/io/state_archive.hpp"
#include "heft/sim/synthetic_log.hpp"
#include "support/test_payloads.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

struct LiveLog {
  std::vector<LogSample> samples;
  StreamLayout layout;
};

LiveLog LiveTestLog(const std::string& name) {
  std::mt19937_64 rng(5);
  const RigidPayload payload = test::RandomPayload(rng);
  SyntheticLogOptions o;
  o.duration_s = 3.0;
  const std::string path = heft::test::TestTmpPath(name);
  WriteSyntheticLog(path, payload, o);
  LogReader reader(path, LogReaderOptions{});
  LiveLog log;
  log.layout = StreamLayout::Of(reader);
  LogSample s;
  while (reader.Next(s)) log.samples.push_back(s);
  return log;
}

TEST(LiveEstimator, ReportsAndCheckpointsFallDueInStreamTimeFromTheFirstSample) {
  const LiveLog log = LiveTestLog("live_schedule.csv");
  ASSERT_GT(log.samples.size(), 1000u);
  LiveSchedule schedule;
  schedule.report_every_s = 0.5;
  schedule.checkpoints = true;
  schedule.checkpoint_every_s = 1.0;
  LiveEstimator live(LogEstimationOptions{}, log.layout, "stream", schedule);
  EstimationSession plain(LogEstimationOptions{}, log.layout, "stream");
  const double t0 = log.samples.front().t;
  double next_report = t0 + 0.5, next_checkpoint = t0 + 1.0;
  std::size_t reports = 0, checkpoints = 0;
  CompensatedSample contact;
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    const LogSample& s = log.samples[i];
    const LiveStep step = live.Push(s, contact);
    plain.Push(s);
    EXPECT_FALSE(step.replayed);
    EXPECT_FALSE(step.contact);  // no compensation asked for
    EXPECT_EQ(step.first, i == 0);
    EXPECT_GE(step.push_seconds, 0.0);
    const bool report = s.t >= next_report, checkpoint = s.t >= next_checkpoint;
    EXPECT_EQ(step.report_due, report) << "t = " << s.t;
    EXPECT_EQ(step.checkpoint_due, checkpoint) << "t = " << s.t;
    if (report) {
      next_report = s.t + 0.5;
      ++reports;
    }
    if (checkpoint) {
      next_checkpoint = s.t + 1.0;
      ++checkpoints;
    }
  }
  EXPECT_GE(reports, 5u);
  EXPECT_GE(checkpoints, 2u);
  EXPECT_TRUE(live.started());
  EXPECT_EQ(live.first_t(), t0);
  EXPECT_EQ(live.last_t(), log.samples.back().t);
  EXPECT_EQ(live.rows_replayed(), 0u);
  StateWriter a, b;
  live.session().SaveState(a);
  plain.SaveState(b);
  EXPECT_TRUE(a.bytes() == b.bytes());  // the live loop adds nothing to the estimate
}

TEST(LiveEstimator, WithoutAReportIntervalOnlyCheckpointsFallDue) {
  const LiveLog log = LiveTestLog("live_final_only.csv");
  LiveSchedule schedule;  // report_every_s 0: the final estimate only; no checkpoints
  LiveEstimator live(LogEstimationOptions{}, log.layout, "stream", schedule);
  CompensatedSample contact;
  for (const LogSample& s : log.samples) {
    const LiveStep step = live.Push(s, contact);
    EXPECT_FALSE(step.report_due);
    EXPECT_FALSE(step.checkpoint_due);
  }
}

TEST(LiveEstimator, AResumedRunSkipsTheCheckpointsSamplesAndEndsWhereTheWholeRunEnds) {
  const LiveLog log = LiveTestLog("live_resume.csv");
  const std::size_t k = log.samples.size() / 2;
  LiveEstimator whole(LogEstimationOptions{}, log.layout, "stream", LiveSchedule{});
  LiveEstimator first(LogEstimationOptions{}, log.layout, "stream", LiveSchedule{});
  CompensatedSample contact;
  for (const LogSample& s : log.samples) (void)whole.Push(s, contact);
  for (std::size_t i = 0; i < k; ++i) (void)first.Push(log.samples[i], contact);
  StateWriter saved;
  first.session().SaveState(saved);

  LiveEstimator resumed(LogEstimationOptions{}, log.layout, "stream", LiveSchedule{});
  StateReader r(saved.bytes(), "checkpoint");
  resumed.session().LoadState(r);
  resumed.Resumed();
  // The stream starts again from its beginning (a source replaying its recent past).
  for (std::size_t i = 0; i < log.samples.size(); ++i) {
    const LiveStep step = resumed.Push(log.samples[i], contact);
    EXPECT_EQ(step.replayed, i < k) << i;
    EXPECT_EQ(step.first, i == k) << i;
  }
  EXPECT_EQ(resumed.rows_replayed(), k);
  EXPECT_EQ(resumed.first_t(), log.samples[k].t);
  StateWriter a, b;
  whole.session().SaveState(a);
  resumed.session().SaveState(b);
  EXPECT_TRUE(a.bytes() == b.bytes());
}

TEST(LiveEstimator, CompensationStartsWithTheFirstEstimateAndIsTheCompensatorsContact) {
  const LiveLog log = LiveTestLog("live_compensate.csv");
  LiveSchedule schedule;
  schedule.report_every_s = 1.0;
  schedule.compensate = true;
  LogEstimationOptions options;
  LiveEstimator live(options, log.layout, "stream", schedule);
  EstimationSession shadow(options, log.layout, "stream");
  std::unique_ptr<PayloadCompensator> reference;
  std::size_t contacts = 0;
  bool estimated = false;
  for (const LogSample& s : log.samples) {
    CompensatedSample contact;
    const LiveStep step = live.Push(s, contact);
    shadow.Push(s);
    const ConditionedSample* c = shadow.LastConditioned();
    EXPECT_EQ(step.contact, estimated && c != nullptr);
    if (step.contact) {
      ++contacts;
      CompensatedSample expected;
      reference->Compensate(*c, expected);
      EXPECT_EQ(contact.t, expected.t);
      EXPECT_EQ(contact.contact, expected.contact);
      EXPECT_EQ(contact.std, expected.std);
    }
    if (step.report_due) {
      const EstimationResult r = live.session().Result(StreamCounts{});
      live.CompensateWith(r);
      CompensationPayload p;
      p.phi = r.consistent_phi;
      p.covariance = r.covariance;
      p.has_wrench_sign = true;
      reference = std::make_unique<PayloadCompensator>(p, CompensatorOptions{});
      estimated = true;
    }
  }
  EXPECT_GT(contacts, log.samples.size() / 2);
}

TEST(LiveEstimator, WithoutCompensationAnEstimateGivesNoContact) {
  const LiveLog log = LiveTestLog("live_no_compensate.csv");
  LiveSchedule schedule;
  schedule.report_every_s = 0.5;
  LiveEstimator live(LogEstimationOptions{}, log.layout, "stream", schedule);
  CompensatedSample contact;
  for (const LogSample& s : log.samples) {
    const LiveStep step = live.Push(s, contact);
    EXPECT_FALSE(step.contact);
    if (step.report_due) live.CompensateWith(live.session().Result(StreamCounts{}));
  }
}

TEST(LiveEstimator, KeepLatestChangesKeepsTheLastOnes) {
  EstimationResult r;
  for (int i = 0; i < 5; ++i) {
    DetectedChange c;
    c.t = i;
    r.change_detection.changes.push_back(c);
  }
  EXPECT_EQ(KeepLatestChanges(r, 8), 0u);
  EXPECT_EQ(r.change_detection.changes.size(), 5u);
  EXPECT_EQ(KeepLatestChanges(r, 2), 3u);
  ASSERT_EQ(r.change_detection.changes.size(), 2u);
  EXPECT_EQ(r.change_detection.changes[0].t, 3.0);
  EXPECT_EQ(r.change_detection.changes[1].t, 4.0);
}

TEST(LiveEstimator, ContactLineIsJsonOfTheSampleOrNothingWhenItDoesNotFit) {
  CompensatedSample s;
  s.t = 1.5;
  s.contact << 1, -2, 3, 0.25, -0.5, 0.125;
  s.std << 0.1, 0.1, 0.1, 0.01, 0.01, 0.01;
  char buf[512];
  const std::size_t n = FormatContactLine(s, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, n),
            "{\"type\":\"contact\",\"t\":1.500000000,\"wrench\":[1,-2,3,0.25,-0.5,0.125],"
            "\"std\":[0.1,0.1,0.1,0.01,0.01,0.01]}");
  char small[20];
  EXPECT_EQ(FormatContactLine(s, small, sizeof small), 0u);
}

}  // namespace
}  // namespace heft
