#pragma once
// In-process radio network of the simulator.
//
// Graph: nodes i and j are linked in a slot when both are alive, |p_i - p_j| <= radio_range_m and the
// optional line-of-sight callback says the straight path between them is clear (the simulator plugs in
// its buildings). Transmission is a broadcast: every linked neighbour receives a copy independently with
// probability 1 - packet_loss_probability (one draw per link and copy from a seeded 64-bit Mersenne
// Twister, in a fixed order, so runs are bit-identical for a seed).
//
// Timing: a message published in slot k is transmitted over the slot-(k + slots_per_hop) graph and
// received there (hop 1); a receiver relays it (if hops < hop_limit) the same way, so hop h arrives
// in slot k + h * slots_per_hop. A node delivers each (origin, sequence) to its tracker once and
// relays it once. Node failure: from failure time on a node neither publishes, receives nor relays.
//
// One slot of the simulator, per UAV i (see tests/network/test_network_tracking.cpp):
//   net.begin_slot(k, t_k, uav_positions);               // graph of slot k, deliveries due at k
//   for (const RadarMessage& m : net.receive(i)) tracker[i].add(m.measurements());
//   tracker[i].add(own_frame); net.publish(i, message_of(own_frame));
//   tracker[i].step(t_k);
// The message's origin_pose also gives the planner the other UAVs' last known positions.
#include <cstdint>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "drn/network/transport.hpp"

namespace drn::network {

struct NodeFailure {
  int node_id = -1;
  double time_s = 0.0;  ///< the node is dead from this time on (s)
};

struct NetworkConfig {
  int node_count = 0;
  double radio_range_m = 100.0;           ///< maximum link length (m)
  int hop_limit = 1;                      ///< links a message may traverse (1 = neighbours only)
  int slots_per_hop = 1;                  ///< delay added by each link (slots), >= 1
  double packet_loss_probability = 0.0;   ///< per link and copy, in [0, 1]
  std::uint64_t seed = 1;
  std::vector<NodeFailure> failures;

  /// Empty if valid, else a sentence naming the first bad field, its value and what is expected.
  std::string check() const;
};

/// Line of sight between two points (ENU, m): true when the radio path is clear.
using LineOfSight = std::function<bool(const Eigen::Vector3d&, const Eigen::Vector3d&)>;

struct NetworkCounters {
  std::uint64_t published = 0;
  std::uint64_t publish_refused = 0;   ///< from a failed or unknown node
  std::uint64_t link_attempts = 0;     ///< copies sent over existing links
  std::uint64_t lost = 0;              ///< copies dropped by packet loss
  std::uint64_t delivered = 0;         ///< first copies handed to a node's inbox
  std::uint64_t duplicates = 0;        ///< later copies of a message a node already had
  std::uint64_t relayed = 0;           ///< relays queued
  std::uint64_t expired = 0;           ///< queued transmissions whose sender had failed
};

class InProcessNetwork final : public Transport {
 public:
  /// Throws std::invalid_argument with config.check()'s message if the configuration is invalid.
  explicit InProcessNetwork(const NetworkConfig& config, LineOfSight line_of_sight = {});

  /// Starts slot `slot` (strictly increasing) at `time_s`: rebuilds the graph from the nodes' positions
  /// (size node_count), performs the transmissions due in this slot and fills the inboxes.
  /// Returns false (nothing done) if positions has the wrong size or slot does not increase.
  bool begin_slot(std::int64_t slot, double time_s, std::span<const Eigen::Vector3d> positions);

  void publish(int node_id, const RadarMessage& msg) override;
  std::span<const RadarMessage> receive(int node_id) const override;

  bool alive(int node_id) const;
  /// Link between a and b in the current slot's graph.
  bool linked(int a, int b) const;
  /// Current neighbours of a node, ascending ids.
  std::span<const int> neighbours(int node_id) const;
  const NetworkCounters& counters() const { return counters_; }
  const NetworkConfig& config() const { return config_; }

 private:
  struct Transmission {
    std::int64_t due_slot = 0;
    int sender = -1;
    RadarMessage msg;
  };
  struct SeenWindow {  ///< sequences of one origin seen by one node: the highest and 63 below it
    bool any = false;
    std::uint64_t highest = 0;
    std::uint64_t bits = 0;
  };
  bool mark_seen(int node, int origin, std::uint64_t seq);  ///< false if seen already
  double uniform();
  void rebuild_graph(std::span<const Eigen::Vector3d> positions);

  NetworkConfig config_;
  LineOfSight line_of_sight_;
  std::mt19937_64 rng_;
  std::int64_t slot_ = 0;
  bool started_ = false;
  double time_s_ = 0.0;
  std::vector<std::uint8_t> adjacency_;       ///< node_count^2
  std::vector<std::vector<int>> neighbours_;  ///< per node
  std::vector<std::vector<RadarMessage>> inbox_;
  std::vector<Transmission> in_flight_;
  std::vector<Transmission> relays_;          ///< scratch for one slot's relays
  std::vector<SeenWindow> seen_;              ///< node_count^2: [node * n + origin]
  std::vector<std::uint64_t> next_sequence_;  ///< per origin
  std::vector<double> failure_time_s_;        ///< per node, +inf if it never fails
  NetworkCounters counters_;
};

}  // namespace drn::network
