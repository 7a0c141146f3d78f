// The thread team: every chunk of a loop runs exactly once, on a valid member, for any member and chunk count; a member
// that is late leaves its home block to the others, who take it from the back.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

#include "parallel/team.hpp"

namespace sedem::parallel {
namespace {

class TeamTest : public ::testing::Test {
 protected:
  void TearDown() override { Team::instance().set_threads(1); }
};

TEST_F(TeamTest, EveryChunkRunsOnceOnAValidMember) {
  Team& team = Team::instance();
  for (int threads : {2, 3, 4}) {
    team.set_threads(threads);
    for (std::uint32_t chunks : {1u, 2u, 3u, 5u, 7u, 16u, 64u, 100u}) {
      std::vector<std::atomic<int>> runs(chunks);
      std::atomic<int> bad_member{0};
      for (int loop = 0; loop < 200; ++loop)
        team.run(chunks, [&](std::uint32_t c, int member) {
          runs[c].fetch_add(1, std::memory_order_relaxed);
          if (member < 0 || member >= threads) bad_member.fetch_add(1, std::memory_order_relaxed);
        });
      for (std::uint32_t c = 0; c < chunks; ++c)
        EXPECT_EQ(runs[c].load(), 200) << "threads " << threads << ", chunks " << chunks << ", chunk " << c;
      EXPECT_EQ(bad_member.load(), 0);
    }
  }
}

TEST_F(TeamTest, ALateMembersBlockIsTakenByTheOthersFromItsBack) {
  Team& team = Team::instance();
  team.set_threads(2);
  // 8 chunks: member 0's home block is 0..3, member 1's is 4..7. Member 1 is slowed down on whatever it takes first;
  // member 0 finishes its own block and then takes member 1's remaining chunks, the last first.
  constexpr std::uint32_t kChunks = 8;
  std::vector<int> ran_by(kChunks, -1);
  const auto start = std::chrono::steady_clock::now();
  team.run(kChunks, [&](std::uint32_t c, int member) {
    ran_by[c] = member;
    if (member == 1) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  });
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  int stolen = 0;
  for (std::uint32_t c = 4; c < kChunks; ++c) stolen += ran_by[c] == 0;
  for (std::uint32_t c = 0; c < 4; ++c) EXPECT_EQ(ran_by[c], 0) << "chunk " << c << " of member 0's own block";
  EXPECT_GE(stolen, 3) << "member 0 should have taken all but (at most) the one chunk member 1 was slow on";
  EXPECT_LT(seconds, 4 * 0.05) << "the slow member's chunks were not taken over";
}

}  // namespace
}  // namespace sedem::parallel
