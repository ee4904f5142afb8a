// The loop's single-producer single-consumer ring: capacity, order, two threads, no allocation.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "runtime/spsc_ring.h"
#include "runtime/tick_record.h"
#include "support/alloc_counter.h"

namespace armctl {
namespace {

TEST(SpscRing, RejectsCapacityThatIsNotAPowerOfTwo) {
  EXPECT_THROW(SpscRing<int>(3), std::invalid_argument);
  EXPECT_THROW(SpscRing<int>(0), std::invalid_argument);
  EXPECT_NO_THROW(SpscRing<int>(4));
}

TEST(SpscRing, FullAndEmpty) {
  SpscRing<int> r(4);
  int v = 0;
  EXPECT_FALSE(r.pop(v));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(r.push(i));
  EXPECT_FALSE(r.push(99)) << "a full ring must refuse, not overwrite";
  EXPECT_EQ(r.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(r.pop(v));
    EXPECT_EQ(v, i);
  }
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, WrapsAroundKeepingOrder) {
  SpscRing<int> r(8);
  int next_in = 0, next_out = 0, v = 0;
  for (int round = 0; round < 100; ++round) {  // indices pass the capacity many times
    for (int i = 0; i < 5; ++i) ASSERT_TRUE(r.push(next_in++));
    for (int i = 0; i < 5; ++i) {
      ASSERT_TRUE(r.pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
  EXPECT_EQ(r.size(), 0u);
}

TEST(SpscRing, TwoThreadStressLosesNothingAndKeepsOrder) {
  SpscRing<std::uint64_t> r(1024);
  constexpr std::uint64_t kN = 300'000;
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < kN; ++i) {
      while (!r.push(i)) ++refused;  // retry: here we want every element through
    }
  });
  std::uint64_t expected = 0, v = 0;
  bool in_order = true;
  while (expected < kN) {
    if (r.pop(v)) {
      in_order = in_order && v == expected;
      ++expected;
    }
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(expected, kN);
  EXPECT_FALSE(r.pop(v));
}

TEST(SpscRing, PushAndPopDoNotAllocate) {
  ARMCTL_SKIP_IF_ALLOCATIONS_UNCOUNTED();
  SpscRing<TickRecord> r(16);
  TickRecord rec{}, out{};
  const std::size_t before = test::allocations_on_this_thread();
  for (int i = 0; i < 1000; ++i) {
    (void)r.push(rec);
    (void)r.pop(out);
  }
  EXPECT_EQ(test::allocations_on_this_thread(), before);
}

}  // namespace
}  // namespace armctl
