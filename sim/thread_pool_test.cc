#include "sim/thread_pool.h"

#include <atomic>
#include <numeric>

#include <gtest/gtest.h>

namespace procamsim {
namespace {

TEST(ThreadPoolTest, EveryItemRunsExactlyOnceAcrossManyRounds) {
  for (int threads : {1, 2, 4}) {
    ThreadPool pool(threads);
    EXPECT_EQ(pool.size(), threads);
    for (int round = 0; round < 50; ++round) {
      std::vector<int> hits(1000, 0);
      pool.ParallelFor(int(hits.size()), [&](int i) { hits[i]++; });
      EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 1000);
      EXPECT_EQ(*std::min_element(hits.begin(), hits.end()), 1);
    }
  }
}

TEST(ThreadPoolTest, FlushToZeroIsOnInsideTasks) {
  ThreadPool pool(2);
  std::atomic<int> flushed{0};
  volatile float tiny = 1e-30f;
  pool.ParallelFor(64, [&](int) {
    const float x = tiny * 1e-10f;  // a denormal without FTZ
    if (x == 0.0f) flushed++;
  });
  EXPECT_EQ(flushed.load(), 64);
}

}  // namespace
}  // namespace procamsim
