#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>

#include "imfphd/core/compact_vector.hpp"
#include "imfphd/gaussian/gm_component.hpp"

namespace imfphd {
namespace {

TEST(CompactVector, BehavesAsAVectorOfItsElements) {
  CompactVector<std::string> v;
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(v.begin(), v.end());
  v.push_back("a");
  v.push_back(std::string("b"));
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[0], "a");
  EXPECT_EQ(v[1], "b");
  v.resize(3);
  EXPECT_EQ(v.size(), 3u);
  EXPECT_EQ(v[2], "");
  v.assign(2, "x");
  EXPECT_EQ(v, (CompactVector<std::string>{"x", "x"}));
  std::string joined;
  for (const auto& s : v) joined += s;
  EXPECT_EQ(joined, "xx");
  v.clear();
  EXPECT_TRUE(v.empty());
  v = {"p", "q", "r"};
  EXPECT_EQ(v.size(), 3u);
  v.resize(0);
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(v, CompactVector<std::string>{});
}

TEST(CompactVector, CopiesAreDeepAndMovesTakeTheElements) {
  CompactVector<std::string> a{"one", "two"};
  CompactVector<std::string> b = a;
  b[0] = "changed";
  EXPECT_EQ(a[0], "one");
  EXPECT_FALSE(a == b);
  CompactVector<std::string> c;
  c = a;
  c.push_back("three");
  EXPECT_EQ(a.size(), 2u);
  EXPECT_EQ(c.size(), 3u);
  // Assigning an empty one empties, whatever was there.
  c = CompactVector<std::string>{};
  EXPECT_TRUE(c.empty());
  CompactVector<std::string> d = std::move(a);
  EXPECT_EQ(d, (CompactVector<std::string>{"one", "two"}));
  a = d;  // a moved-from one is usable again
  EXPECT_EQ(a, d);
  a = a;  // self-assignment keeps the elements
  EXPECT_EQ(a.size(), 2u);
}

TEST(CompactVector, ComponentsWithModelMomentsCopyThem) {
  GmComponent<4> c;
  c.w = 0.5;
  c.m.setConstant(1.0);
  c.P.setIdentity();
  c.models = {{0.25, c.m, c.P}, {0.75, 2.0 * c.m, 3.0 * c.P}};
  GmComponent<4> copy = c;
  copy.models[1].theta = 0.0;
  EXPECT_EQ(c.models[1].theta, 0.75);
  EXPECT_EQ(copy.models[1].m, 2.0 * c.m);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(&c) % 64, 0u);
}

}  // namespace
}  // namespace imfphd
