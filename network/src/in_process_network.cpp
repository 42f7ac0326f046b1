#include "drn/network/in_process_network.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace drn::network {

std::string NetworkConfig::check() const {
  std::ostringstream os;
  if (node_count < 1) os << "network config: node_count = " << node_count << ", expected >= 1";
  else if (!(radio_range_m >= 0.0) || !std::isfinite(radio_range_m))
    os << "network config: radio_range_m = " << radio_range_m << ", expected finite and >= 0";
  else if (hop_limit < 1) os << "network config: hop_limit = " << hop_limit << ", expected >= 1";
  else if (slots_per_hop < 1) os << "network config: slots_per_hop = " << slots_per_hop << ", expected >= 1";
  else if (!(packet_loss_probability >= 0.0 && packet_loss_probability <= 1.0))
    os << "network config: packet_loss_probability = " << packet_loss_probability << ", expected in [0, 1]";
  else
    for (const NodeFailure& f : failures)
      if (f.node_id < 0 || f.node_id >= node_count || std::isnan(f.time_s)) {
        os << "network config: failure of node " << f.node_id << " at " << f.time_s
           << " s, expected a node id in [0, " << node_count << ") and a time";
        break;
      }
  return os.str();
}

InProcessNetwork::InProcessNetwork(const NetworkConfig& config, LineOfSight line_of_sight)
    : config_(config), line_of_sight_(std::move(line_of_sight)), rng_(config.seed) {
  if (const std::string err = config_.check(); !err.empty()) throw std::invalid_argument(err);
  const auto n = static_cast<std::size_t>(config_.node_count);
  adjacency_.assign(n * n, 0);
  neighbours_.assign(n, {});
  inbox_.assign(n, {});
  for (std::size_t i = 0; i < n; ++i) {
    neighbours_[i].reserve(n);
    inbox_[i].reserve(4 * n);
  }
  in_flight_.reserve(8 * n * static_cast<std::size_t>(config_.hop_limit));
  relays_.reserve(8 * n);
  seen_.assign(n * n, SeenWindow{});
  next_sequence_.assign(n, 0);
  failure_time_s_.assign(n, std::numeric_limits<double>::infinity());
  for (const NodeFailure& f : config_.failures) {
    double& t = failure_time_s_[static_cast<std::size_t>(f.node_id)];
    t = std::min(t, f.time_s);
  }
}

double InProcessNetwork::uniform() {
  // 53 random bits -> [0, 1): the same numbers on every platform (std::uniform_real_distribution is
  // implementation-defined, the Mersenne Twister's output is not).
  return static_cast<double>(rng_() >> 11) * 0x1.0p-53;
}

bool InProcessNetwork::alive(int node_id) const {
  if (node_id < 0 || node_id >= config_.node_count) return false;
  return time_s_ < failure_time_s_[static_cast<std::size_t>(node_id)];
}

bool InProcessNetwork::linked(int a, int b) const {
  if (a < 0 || b < 0 || a >= config_.node_count || b >= config_.node_count) return false;
  return adjacency_[static_cast<std::size_t>(a * config_.node_count + b)] != 0;
}

std::span<const int> InProcessNetwork::neighbours(int node_id) const {
  if (node_id < 0 || node_id >= config_.node_count) return {};
  return neighbours_[static_cast<std::size_t>(node_id)];
}

std::span<const RadarMessage> InProcessNetwork::receive(int node_id) const {
  if (node_id < 0 || node_id >= config_.node_count) return {};
  return inbox_[static_cast<std::size_t>(node_id)];
}

void InProcessNetwork::rebuild_graph(std::span<const Eigen::Vector3d> positions) {
  const int n = config_.node_count;
  std::fill(adjacency_.begin(), adjacency_.end(), 0);
  for (auto& nb : neighbours_) nb.clear();
  for (int i = 0; i < n; ++i) {
    if (!alive(i) || !positions[static_cast<std::size_t>(i)].allFinite()) continue;
    for (int j = i + 1; j < n; ++j) {
      if (!alive(j) || !positions[static_cast<std::size_t>(j)].allFinite()) continue;
      const Eigen::Vector3d& a = positions[static_cast<std::size_t>(i)];
      const Eigen::Vector3d& b = positions[static_cast<std::size_t>(j)];
      if ((a - b).norm() > config_.radio_range_m) continue;
      if (line_of_sight_ && !line_of_sight_(a, b)) continue;
      adjacency_[static_cast<std::size_t>(i * n + j)] = adjacency_[static_cast<std::size_t>(j * n + i)] = 1;
    }
  }
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      if (adjacency_[static_cast<std::size_t>(i * n + j)]) neighbours_[static_cast<std::size_t>(i)].push_back(j);
}

bool InProcessNetwork::mark_seen(int node, int origin, std::uint64_t seq) {
  SeenWindow& w = seen_[static_cast<std::size_t>(node * config_.node_count + origin)];
  if (!w.any) {
    w = SeenWindow{true, seq, 1};
    return true;
  }
  if (seq > w.highest) {
    const std::uint64_t shift = seq - w.highest;
    w.bits = shift >= 64 ? 0 : (w.bits << shift);
    w.bits |= 1;
    w.highest = seq;
    return true;
  }
  const std::uint64_t back = w.highest - seq;
  if (back >= 64) return false;  // too old to tell: treat as a duplicate
  const std::uint64_t bit = std::uint64_t{1} << back;
  if (w.bits & bit) return false;
  w.bits |= bit;
  return true;
}

void InProcessNetwork::publish(int node_id, const RadarMessage& msg) {
  if (!alive(node_id)) {
    ++counters_.publish_refused;
    return;
  }
  ++counters_.published;
  Transmission t;
  t.due_slot = slot_ + config_.slots_per_hop;
  t.sender = node_id;
  t.msg = msg;
  t.msg.origin_id = node_id;
  t.msg.sender_id = node_id;
  t.msg.sequence = next_sequence_[static_cast<std::size_t>(node_id)]++;
  t.msg.hops = 0;
  mark_seen(node_id, node_id, t.msg.sequence);  // so its own message is never delivered back to it
  in_flight_.push_back(t);
}

bool InProcessNetwork::begin_slot(std::int64_t slot, double time_s, std::span<const Eigen::Vector3d> positions) {
  if (positions.size() != static_cast<std::size_t>(config_.node_count) || (started_ && slot <= slot_)) return false;
  started_ = true;
  slot_ = slot;
  time_s_ = time_s;
  for (auto& box : inbox_) box.clear();
  rebuild_graph(positions);

  relays_.clear();
  std::size_t keep = 0;
  for (std::size_t q = 0; q < in_flight_.size(); ++q) {
    Transmission& t = in_flight_[q];
    if (t.due_slot > slot_) {
      if (keep != q) in_flight_[keep] = t;
      ++keep;
      continue;
    }
    if (!alive(t.sender)) {
      ++counters_.expired;
      continue;
    }
    for (int r : neighbours_[static_cast<std::size_t>(t.sender)]) {
      ++counters_.link_attempts;
      if (config_.packet_loss_probability > 0.0 && uniform() < config_.packet_loss_probability) {
        ++counters_.lost;
        continue;
      }
      if (!mark_seen(r, t.msg.origin_id, t.msg.sequence)) {
        ++counters_.duplicates;
        continue;
      }
      RadarMessage copy = t.msg;
      copy.hops = t.msg.hops + 1;
      copy.sender_id = t.sender;
      inbox_[static_cast<std::size_t>(r)].push_back(copy);
      ++counters_.delivered;
      if (copy.hops < config_.hop_limit) {
        relays_.push_back(Transmission{slot_ + config_.slots_per_hop, r, copy});
        ++counters_.relayed;
      }
    }
  }
  in_flight_.resize(keep);
  for (const Transmission& t : relays_) in_flight_.push_back(t);
  return true;
}

}  // namespace drn::network
