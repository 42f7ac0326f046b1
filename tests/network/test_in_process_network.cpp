// In-process network: graph from radio range and line of sight, one slot per hop, hop limit,
// duplicate suppression, seeded packet loss, node failure.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "drn/network/in_process_network.hpp"

namespace drn::network {
namespace {

RadarMessage frame_at(double t) {
  RadarMessage m;
  m.measurement_time_s = t;
  tracking::RadarMeasurement z;
  z.time_s = t;
  z.set(tracking::Component::kRange, 42.0, 1.0);
  m.add(z);
  return m;
}

// Chain 0 - 1 - 2 - 3, 80 m apart: only consecutive nodes are within 100 m.
std::vector<Eigen::Vector3d> chain(int n) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(80.0 * i, 0.0, 50.0);
  return p;
}

NetworkConfig config(int n, int hop_limit) {
  NetworkConfig c;
  c.node_count = n;
  c.hop_limit = hop_limit;
  return c;
}

TEST(InProcessNetwork, LinksFollowRadioRangeAndLineOfSight) {
  const std::vector<Eigen::Vector3d> p = {{0, 0, 50}, {100.0, 0, 50}, {0, 100.001, 50}, {0, -60, 50}};
  // Node 3 is behind a "building" for node 1 only.
  auto los = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    return !((a.x() > 99 && b.y() < -50) || (b.x() > 99 && a.y() < -50));
  };
  InProcessNetwork net(config(4, 1), los);
  ASSERT_TRUE(net.begin_slot(0, 0.0, p));
  EXPECT_TRUE(net.linked(0, 1));   // exactly 100 m: in range
  EXPECT_FALSE(net.linked(0, 2));  // 100.001 m
  EXPECT_TRUE(net.linked(0, 3));
  EXPECT_FALSE(net.linked(1, 3));  // 116.6 m: out of range
  EXPECT_TRUE(net.linked(1, 0));   // symmetric
  ASSERT_EQ(net.neighbours(0).size(), 2u);
  EXPECT_EQ(net.neighbours(0)[0], 1);
  EXPECT_EQ(net.neighbours(0)[1], 3);
  // Blocked although in range: node 3 moves to 68 m from node 1 (and 81 m from node 0).
  std::vector<Eigen::Vector3d> q = p;
  q[3] = {60.0, -55.0, 50.0};
  ASSERT_TRUE(net.begin_slot(1, 0.5, q));
  EXPECT_FALSE(net.linked(1, 3));
  EXPECT_TRUE(net.linked(0, 3));
  EXPECT_FALSE(net.begin_slot(1, 0.5, q));                 // slot must increase
  EXPECT_FALSE(net.begin_slot(2, 1.0, std::span(q).first(3)));  // wrong size
}

TEST(InProcessNetwork, OneSlotPerHopUpToTheHopLimit) {
  for (int hop_limit : {2, 3}) {
    InProcessNetwork net(config(4, hop_limit));
    const auto p = chain(4);
    std::vector<std::vector<int>> arrivals(4);  // slot of arrival per node
    for (int slot = 0; slot < 6; ++slot) {
      ASSERT_TRUE(net.begin_slot(slot, 0.5 * slot, p));
      for (int n = 0; n < 4; ++n)
        for (const RadarMessage& m : net.receive(n)) {
          EXPECT_EQ(m.origin_id, 0);
          EXPECT_EQ(m.hops, n);  // node n is n hops from node 0
          EXPECT_EQ(m.sender_id, n - 1);
          EXPECT_EQ(m.measurement_time_s, 0.0);
          EXPECT_EQ(m.detection_count, 1);
          arrivals[n].push_back(slot);
        }
      if (slot == 0) net.publish(0, frame_at(0.0));
    }
    EXPECT_TRUE(arrivals[0].empty());  // never back to its origin
    EXPECT_EQ(arrivals[1], std::vector<int>{1});
    EXPECT_EQ(arrivals[2], std::vector<int>{2});
    if (hop_limit == 3) {
      EXPECT_EQ(arrivals[3], std::vector<int>{3});
    } else {
      EXPECT_TRUE(arrivals[3].empty());
    }
  }
}

TEST(InProcessNetwork, SlotsPerHopDelaysEachHop) {
  NetworkConfig c = config(3, 2);
  c.slots_per_hop = 2;
  InProcessNetwork net(c);
  const auto p = chain(3);
  std::vector<int> at1, at2;
  for (int slot = 0; slot < 8; ++slot) {
    ASSERT_TRUE(net.begin_slot(slot, slot, p));
    if (!net.receive(1).empty()) at1.push_back(slot);
    if (!net.receive(2).empty()) at2.push_back(slot);
    if (slot == 0) net.publish(0, frame_at(0.0));
  }
  EXPECT_EQ(at1, std::vector<int>{2});
  EXPECT_EQ(at2, std::vector<int>{4});
}

TEST(InProcessNetwork, EachMessageDeliveredOnceOverManyPaths) {
  // Four nodes all within range, hop limit 3: every node hears every message directly and again
  // through relays; each must be delivered once, the rest counted as duplicates.
  const std::vector<Eigen::Vector3d> p = {{0, 0, 50}, {30, 0, 50}, {0, 30, 50}, {30, 30, 50}};
  InProcessNetwork net(config(4, 3));
  std::vector<int> count(4, 0);
  for (int slot = 0; slot < 6; ++slot) {
    ASSERT_TRUE(net.begin_slot(slot, slot, p));
    for (int n = 0; n < 4; ++n) count[n] += static_cast<int>(net.receive(n).size());
    if (slot == 0)
      for (int n = 0; n < 4; ++n) net.publish(n, frame_at(0.0));
  }
  for (int n = 0; n < 4; ++n) EXPECT_EQ(count[n], 3) << n;
  EXPECT_EQ(net.counters().delivered, 12u);
  EXPECT_GT(net.counters().duplicates, 0u);
}

TEST(InProcessNetwork, PacketLossRateAndDeterminism) {
  // One link, 4000 messages at 30 % loss: delivered ~ Binomial(4000, 0.7); 4 standard deviations
  // (sqrt(4000 * 0.21) = 29) is the tolerance.
  NetworkConfig c = config(2, 1);
  c.packet_loss_probability = 0.3;
  auto run = [&](std::uint64_t seed) {
    c.seed = seed;
    InProcessNetwork net(c);
    const std::vector<Eigen::Vector3d> p = {{0, 0, 50}, {50, 0, 50}};
    std::vector<bool> got;
    for (int slot = 0; slot <= 4000; ++slot) {
      net.begin_slot(slot, slot, p);
      if (slot > 0) got.push_back(!net.receive(1).empty());
      if (slot < 4000) net.publish(0, frame_at(slot));
    }
    return got;
  };
  const std::vector<bool> a = run(7), b = run(7), other = run(8);
  const long delivered = std::count(a.begin(), a.end(), true);
  EXPECT_NEAR(static_cast<double>(delivered), 0.7 * 4000, 4.0 * std::sqrt(4000 * 0.21));
  EXPECT_EQ(a, b);      // same seed, same losses
  EXPECT_NE(a, other);  // another seed, other losses
}

TEST(InProcessNetwork, FailedNodeNeitherSendsReceivesNorRelays) {
  NetworkConfig c = config(4, 3);
  c.failures = {{1, 2.0}};  // node 1, the relay between 0 and 2, dies at t = 2 s
  InProcessNetwork net(c);
  const auto p = chain(4);
  int reached2_before = 0, reached2_after = 0, reached1_after = 0;
  for (int slot = 0; slot < 10; ++slot) {
    const double t = 0.5 * slot;
    ASSERT_TRUE(net.begin_slot(slot, t, p));
    for (const RadarMessage& m : net.receive(2))
      if (m.origin_id == 0) (m.measurement_time_s < 1.5 ? reached2_before : reached2_after)++;
    reached1_after += t >= 2.0 ? static_cast<int>(net.receive(1).size()) : 0;
    net.publish(0, frame_at(t));
    net.publish(1, frame_at(t));
  }
  EXPECT_FALSE(net.alive(1));
  EXPECT_FALSE(net.linked(0, 1));
  EXPECT_GT(reached2_before, 0);
  EXPECT_EQ(reached2_after, 0);
  EXPECT_EQ(reached1_after, 0);
  EXPECT_EQ(net.counters().publish_refused, 6u);  // node 1 at t = 2.0 .. 4.5
}

TEST(InProcessNetwork, ConfigCheckNamesTheBadField) {
  NetworkConfig c = config(3, 1);
  EXPECT_EQ(c.check(), "");
  c.packet_loss_probability = 1.5;
  EXPECT_NE(c.check().find("packet_loss_probability = 1.5"), std::string::npos);
  c.packet_loss_probability = 0.0;
  c.failures = {{7, 1.0}};
  EXPECT_NE(c.check().find("node 7"), std::string::npos);
  EXPECT_THROW(InProcessNetwork{c}, std::invalid_argument);
  c.failures.clear();
  InProcessNetwork net(c);
  net.publish(9, frame_at(0.0));  // unknown node: refused, no crash
  EXPECT_EQ(net.counters().publish_refused, 1u);
  EXPECT_TRUE(net.receive(-1).empty());
}

}  // namespace
}  // namespace drn::network
