// The ranks as threads (parallel/ranks/thread_comm.hpp): every collective on 3 ranks against what it must give, many
// times in a row (the alternating buffers), and a failed rank ending the others' waits instead of hanging them.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <thread>
#include <vector>

#include "parallel/ranks/thread_comm.hpp"

namespace {

using sedem::parallel::RanksAborted;
using sedem::parallel::ThreadBoard;
using sedem::parallel::ThreadComm;

// Runs body(comm) on `ranks` threads, rank 0 on this one; returns what each rank threw (empty: nothing).
template <class Body>
std::vector<std::string> on_ranks(int ranks, Body body) {
  ThreadBoard board(ranks);
  std::vector<std::string> errors(ranks);
  auto as_rank = [&](int r) {
    try {
      ThreadComm comm(board, r);
      body(comm);
    } catch (const RanksAborted&) {
      errors[r] = "aborted";
    } catch (const std::exception& e) {
      errors[r] = e.what();
      board.abort();
    }
  };
  std::vector<std::thread> threads;
  for (int r = 1; r < ranks; ++r) threads.emplace_back(as_rank, r);
  as_rank(0);
  for (auto& t : threads) t.join();
  return errors;
}

TEST(ThreadComm, CollectivesGiveTheirResultsOnEveryRankTimeAfterTime) {
  const auto errors = on_ranks(3, [](ThreadComm& comm) {
    const int r = comm.rank();
    for (int round = 0; round < 200; ++round) {
      // Maxima (NaN wins, from any rank) and exact integer sums, including wrapping limbs.
      double m[3] = {double(r + round), -double(r), r == 1 && round % 2 ? std::nan("") : 0.0};
      comm.max(m, 3);
      ASSERT_EQ(m[0], 2.0 + round);
      ASSERT_EQ(m[1], 0.0);
      ASSERT_EQ(std::isnan(m[2]), round % 2 == 1);
      std::int64_t s[2] = {r + 1, r == 0 ? std::numeric_limits<std::int64_t>::max() : 1};
      comm.sum(s, 2);
      ASSERT_EQ(s[0], 6);
      ASSERT_EQ(s[1], std::numeric_limits<std::int64_t>::min() + 1);  // wraps, as MPI_SUM on int64
      std::int64_t g[1] = {-r};
      comm.max(g, 1);
      ASSERT_EQ(g[0], 0);
      // The per-step exchange: rank r sends r + 1 values (10 r + k) to each other rank, and its maximum along.
      std::vector<double> send, recv(2 * 3);
      std::vector<std::size_t> send_at{0}, recv_at{0};
      for (int to = 0; to < 3; ++to) {
        const int n = to == r ? 0 : r + 1;
        for (int k = 0; k < n; ++k) send.push_back(10 * r + k + round);
        send_at.push_back(send.size());
        recv_at.push_back(recv_at.back() + (to == r ? 0 : to + 1));
      }
      double shift = r == 2 ? 0.5 : 0.25;
      comm.exchange_doubles(send.data(), send_at.data(), recv.data(), recv_at.data(), &shift);
      ASSERT_EQ(shift, 0.5);
      for (int from = 0; from < 3; ++from)
        for (std::size_t k = 0; k < recv_at[from + 1] - recv_at[from]; ++k)
          ASSERT_EQ(recv[recv_at[from] + k], 10.0 * from + static_cast<double>(k) + round);
    }
    // Gathers to rank 0 and to all, in rank order.
    std::vector<std::int64_t> mine(static_cast<std::size_t>(r + 1), r), all;
    sedem::parallel::gather(comm, mine, all, false);
    if (r == 0)
      ASSERT_EQ(all, (std::vector<std::int64_t>{0, 1, 1, 2, 2, 2}));
    else
      ASSERT_TRUE(all.empty());
    std::vector<double> mine_d{double(r)}, all_d;
    sedem::parallel::gather(comm, mine_d, all_d, true);
    ASSERT_EQ(all_d, (std::vector<double>{0, 1, 2}));
    // The exchange of byte streams: rank r sends "r>t" to rank t.
    std::vector<std::vector<char>> out(3);
    for (int t = 0; t < 3; ++t) out[t] = {char('0' + r), '>', char('0' + t)};
    std::vector<std::size_t> offsets;
    const std::vector<char> in = comm.exchange(out, offsets);
    ASSERT_EQ(offsets, (std::vector<std::size_t>{0, 3, 6, 9}));
    for (int from = 0; from < 3; ++from)
      ASSERT_EQ(std::string(in.begin() + offsets[from], in.begin() + offsets[from + 1]),
                (std::string{char('0' + from), '>', char('0' + r)}));
  });
  for (const std::string& e : errors) EXPECT_EQ(e, "");
}

TEST(ThreadComm, AFailedRankEndsTheOthersWaits) {
  // Rank 1 fails before its 50th collective; ranks 0 and 2, waiting in theirs, leave it with RanksAborted.
  const auto errors = on_ranks(3, [](ThreadComm& comm) {
    for (int round = 0; round < 100; ++round) {
      if (comm.rank() == 1 && round == 49) throw std::runtime_error("rank 1 failed");
      double v = round;
      comm.max(&v, 1);
    }
  });
  EXPECT_EQ(errors[0], "aborted");
  EXPECT_EQ(errors[1], "rank 1 failed");
  EXPECT_EQ(errors[2], "aborted");
}

}  // namespace
