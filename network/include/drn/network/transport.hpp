#pragma once
// The interface the trackers see: publish your frame, receive what reached you this slot. The
// simulator uses the in-process network; real middleware can implement the same two calls.
#include <span>

#include "drn/network/message.hpp"

namespace drn::network {

class Transport {
 public:
  virtual ~Transport() = default;
  /// Node `node_id` broadcasts `msg` (its own measurement frame). Never throws; a message from a failed
  /// or unknown node is dropped and counted.
  virtual void publish(int node_id, const RadarMessage& msg) = 0;
  /// Messages that reached `node_id` in the current slot, each at most once (duplicates arriving over
  /// several paths are removed); valid until the next slot begins. Empty for an unknown node.
  virtual std::span<const RadarMessage> receive(int node_id) const = 0;
};

}  // namespace drn::network
