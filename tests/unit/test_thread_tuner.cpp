// The team-size tuner on simulated machines (a step's wall time for each size, given by the test): it keeps the
// faster size, spends little time at the slower one, follows a machine whose faster size changes, and keeps its
// size when a probe does not win by the margin.
#include <gtest/gtest.h>

#include <functional>

#include "parallel/thread_tuner.hpp"

namespace sedem::parallel {
namespace {

struct Outcome {
  int final_size = 0;
  std::map<int, double> seconds_at;
};

// Runs `steps` steps of the simulated machine: step_seconds(size, now) is the wall time of one step.
Outcome simulate(int most, std::int64_t steps, const std::function<double(int, double)>& step_seconds) {
  ThreadTuner tuner(most);
  double now = 0;
  int size = most;
  for (std::int64_t k = 1; k <= steps; ++k) {
    const double dt = step_seconds(size, now);
    now += dt;
    size = tuner.after_step(k, dt);
    EXPECT_GE(size, 1);
    EXPECT_LE(size, most);
  }
  return {size, tuner.seconds_at()};
}

double total(const std::map<int, double>& seconds) {
  double sum = 0;
  for (const auto& [size, s] : seconds) sum += s;
  return sum;
}

TEST(ThreadTuner, KeepsTwoThreadsWhereTheyAreFaster) {
  // 1.8x on two threads, steps of 0.1 ms: 60 s of stepping.
  const Outcome o = simulate(2, 1'000'000, [](int size, double) { return size == 2 ? 0.6e-4 : 1.08e-4; });
  EXPECT_EQ(o.final_size, 2);
  EXPECT_LT(o.seconds_at.at(1) / total(o.seconds_at), 0.03) << "the probes of one thread cost more than 3 %";
}

TEST(ThreadTuner, TakesOneThreadWhereTwoAreSlower) {
  // The VM of README, Performance in a bad hour: two threads 0.8x of one.
  const Outcome o = simulate(2, 500'000, [](int size, double) { return size == 2 ? 1.25e-4 : 1e-4; });
  EXPECT_EQ(o.final_size, 1);
  EXPECT_GT(o.seconds_at.at(1) / total(o.seconds_at), 0.95);
}

TEST(ThreadTuner, FollowsAMachineWhoseFasterSizeChanges) {
  // Two threads slower for the first 20 s, then 1.7x faster.
  auto machine = [](int size, double now) {
    if (now < 20) return size == 2 ? 1.3e-4 : 1e-4;
    return size == 2 ? 0.59e-4 : 1e-4;
  };
  ThreadTuner tuner(2);
  double now = 0;
  int size = 2;
  double at_one_early = 0, at_two_late = 0, late = 0;
  for (std::int64_t k = 1; now < 120; ++k) {
    const double dt = machine(size, now);
    if (now > 5 && now < 20 && size == 1) at_one_early += dt;
    if (now > 90) {
      late += dt;
      if (size == 2) at_two_late += dt;
    }
    now += dt;
    size = tuner.after_step(k, dt);
  }
  EXPECT_GT(at_one_early / 15, 0.95) << "one thread while it was faster";
  EXPECT_GT(at_two_late / late, 0.97) << "two threads once they were faster";
}

TEST(ThreadTuner, KeepsItsSizeWhenAProbeDoesNotWinByTheMargin) {
  // One thread 3 % faster: within the margin, so the run stays on the size it was given.
  const Outcome o = simulate(2, 300'000, [](int size, double) { return size == 2 ? 1.03e-4 : 1e-4; });
  EXPECT_EQ(o.final_size, 2);
}

TEST(ThreadTuner, FindsTheFastestOfManySizes) {
  // 8 cores whose best size is 4 (the step time is least there).
  auto machine = [](int size, double) {
    switch (size) {
      case 1:
        return 4e-4;
      case 2:
        return 2.2e-4;
      case 4:
        return 1.4e-4;
      default:
        return 1.9e-4;
    }
  };
  const Outcome o = simulate(8, 400'000, machine);
  EXPECT_EQ(o.final_size, 4);
  EXPECT_GT(o.seconds_at.at(4) / total(o.seconds_at), 0.8);
  for (const auto& [size, s] : o.seconds_at) EXPECT_TRUE(size == 1 || size == 2 || size == 4 || size == 8) << size;
}

TEST(ThreadTuner, OneThreadHasNothingToChoose) {
  const Outcome o = simulate(1, 1000, [](int, double) { return 1e-3; });
  EXPECT_EQ(o.final_size, 1);
  EXPECT_EQ(o.seconds_at.size(), 1u);
}

TEST(ThreadTuner, SizesThatAreNotPowersOfTwoEndAtTheMost) {
  // Six cores: sizes 1, 2, 4, 6; where more is always faster the run ends at 6.
  const Outcome o = simulate(6, 300'000, [](int size, double) { return 6e-4 / size; });
  EXPECT_EQ(o.final_size, 6);
}

}  // namespace
}  // namespace sedem::parallel
