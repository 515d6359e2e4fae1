#include "scope/foxglove_session.hpp"

#include <bit>
#include <cmath>

#include "recording/little_endian.hpp"
#include "recording/mcap_writer.hpp"
#include "rig/json.hpp"
#include "rig/record_groups.hpp"
#include "scope/json_value.hpp"
#include "scope/scope_options.hpp"

namespace hil::scope {

using recording::put_le;

FoxgloveSession::FoxgloveSession(std::string instance) : instance_(std::move(instance)) {
  rig::Json j;
  j.begin_object()
      .value("op", "serverInfo")
      .value("name", "ehs-hil scope (" + instance_ + ")")
      .begin_array("capabilities")
      .end_array()
      .begin_array("supportedEncodings")
      .end_array()
      .begin_object("metadata")
      .value("instance", instance_)
      .end_object()
      .end_object();
  queue_.push_back({false, j.str()});
}

void FoxgloveSession::columns(std::size_t side, const std::vector<std::string>& columns) {
  std::lock_guard<std::mutex> l(m_);
  if (side > 1 || columns == side_columns_[side]) return;
  side_columns_[side] = columns;
  // The old channels go (their subscriptions with them), the new ones are advertised.
  if (!channels_[side].empty()) {
    rig::Json j;
    j.begin_object().value("op", "unadvertise").begin_array("channelIds");
    for (const auto& c : channels_[side]) {
      j.value(nullptr, static_cast<unsigned long long>(c.id));
      for (auto it = subscriptions_.begin(); it != subscriptions_.end();) {
        it = it->second == c.id ? subscriptions_.erase(it) : std::next(it);
      }
    }
    push_locked({false, j.end_array().end_object().str()});
    channels_[side].clear();
  }
  if (columns.empty()) return;
  std::string header;
  for (const auto& c : columns) header += (header.empty() ? "" : ",") + c;
  const std::string stream = kRoles[side];
  // The tap's values are doubles: every field is float64 (the recordings keep the integers).
  auto layout = recording::make_layout(stream, header, {}, nullptr, rig::group_function(stream));
  if (!layout) {
    status_locked(2, layout.error().message);
    return;
  }
  for (const auto& g : layout->groups()) {
    Channel c;
    c.id = next_channel_++;
    c.topic = "/" + stream + "/" + g;
    c.schema_name = recording::McapWriter::schema_name(stream, g, "Live");
    c.schema = recording::McapWriter::group_definition(*layout, g);
    for (std::size_t i = 0; i < layout->columns.size(); ++i) {
      if (layout->columns[i].group == g) c.columns.push_back(i);
    }
    c.time_column = layout->time_column;
    channels_[side].push_back(std::move(c));
  }
  advertise_locked(channels_[side]);
}

void FoxgloveSession::advertise_locked(const std::vector<Channel>& channels) {
  rig::Json j;
  j.begin_object().value("op", "advertise").begin_array("channels");
  for (const auto& c : channels) {
    j.begin_object()
        .value("id", static_cast<unsigned long long>(c.id))
        .value("topic", c.topic)
        .value("encoding", "cdr")
        .value("schemaName", c.schema_name)
        .value("schema", c.schema)
        .value("schemaEncoding", "ros2msg")
        .end_object();
  }
  push_locked({false, j.end_array().end_object().str()});
}

void FoxgloveSession::rows(std::size_t side, const std::vector<std::vector<double>>& rows) {
  std::lock_guard<std::mutex> l(m_);
  if (side > 1 || subscriptions_.empty()) return;
  for (const auto& [subscription, channel] : subscriptions_) {
    for (const auto& c : channels_[side]) {
      if (c.id != channel) continue;
      for (const auto& row : rows) {
        const double t_s =
            c.time_column >= 0 && static_cast<std::size_t>(c.time_column) < row.size()
                ? row[static_cast<std::size_t>(c.time_column)]
                : 0.0;
        Message m{true, {}};
        m.data.push_back('\x01');  // message data
        put_le(m.data, subscription);
        put_le(m.data,
               std::uint64_t(std::isfinite(t_s) && t_s > 0.0 ? std::llround(t_s * 1e9) : 0));
        m.data.append("\x00\x01\x00\x00", 4);  // CDR, little endian
        for (const std::size_t i : c.columns) {
          put_le(m.data, std::bit_cast<std::uint64_t>(i < row.size() ? row[i] : NAN));
        }
        push_locked(std::move(m));
      }
    }
  }
}

void FoxgloveSession::client_text(std::string_view text) {
  std::lock_guard<std::mutex> l(m_);
  const auto doc = parse_json(text);
  const JsonValue* op = doc ? doc->get("op") : nullptr;
  if (op == nullptr || op->kind != JsonValue::Kind::kString) {
    status_locked(2, "not a message of the protocol (a JSON object with an \"op\")");
    return;
  }
  if (op->text == "subscribe") {
    const JsonValue* subs = doc->get("subscriptions");
    if (subs == nullptr || subs->kind != JsonValue::Kind::kArray) {
      status_locked(2, "subscribe: no \"subscriptions\" array");
      return;
    }
    for (const auto& s : subs->items) {
      const JsonValue* id = s.get("id");
      const JsonValue* channel = s.get("channelId");
      const long long sub = id ? id->index(4294967295.0) : -1;
      const long long ch = channel ? channel->index(4294967295.0) : -1;
      bool known = false;
      for (const auto& side : channels_) {
        for (const auto& c : side) known = known || static_cast<long long>(c.id) == ch;
      }
      if (sub < 0 || !known) {
        status_locked(2, "subscribe: a subscription without an id or a channel advertised");
        continue;
      }
      if (subscriptions_.count(static_cast<std::uint32_t>(sub)) == 0 &&
          subscriptions_.size() >= kMaxSubscriptions) {
        status_locked(2, "subscribe: at most 256 subscriptions");
        continue;
      }
      subscriptions_[static_cast<std::uint32_t>(sub)] = static_cast<std::uint32_t>(ch);
    }
  } else if (op->text == "unsubscribe") {
    const JsonValue* ids = doc->get("subscriptionIds");
    if (ids == nullptr || ids->kind != JsonValue::Kind::kArray) {
      status_locked(2, "unsubscribe: no \"subscriptionIds\" array");
      return;
    }
    for (const auto& id : ids->items) {
      if (const long long sub = id.index(4294967295.0); sub >= 0) {
        subscriptions_.erase(static_cast<std::uint32_t>(sub));
      }
    }
  } else {
    status_locked(2, "'" + op->text.substr(0, 40) +
                         "' is not served: this server is read-only (subscribe, unsubscribe)");
  }
}

void FoxgloveSession::client_binary() {
  std::lock_guard<std::mutex> l(m_);
  status_locked(2, "this server takes no client messages (read-only)");
}

void FoxgloveSession::status_locked(int level, const std::string& message) {
  rig::Json j;
  j.begin_object().value("op", "status").value("level", level).value("message", message);
  push_locked({false, j.end_object().str()});
}

void FoxgloveSession::push_locked(Message m) {
  if (queue_.size() >= kMaxQueued) {
    // The oldest sample goes; an advertisement or a status is kept.
    for (auto it = queue_.begin(); it != queue_.end(); ++it) {
      if (it->binary) {
        queue_.erase(it);
        ++dropped_;
        break;
      }
    }
    if (queue_.size() >= kMaxQueued && m.binary) {
      ++dropped_;
      return;
    }
  }
  queue_.push_back(std::move(m));
  cv_.notify_one();
}

bool FoxgloveSession::next(Message& m) {
  std::unique_lock<std::mutex> l(m_);
  cv_.wait(l, [&] { return closed_ || !queue_.empty(); });
  if (closed_) return false;
  m = std::move(queue_.front());
  queue_.pop_front();
  return true;
}

void FoxgloveSession::close() {
  std::lock_guard<std::mutex> l(m_);
  closed_ = true;
  cv_.notify_all();
}

std::uint64_t FoxgloveSession::dropped() {
  std::lock_guard<std::mutex> l(m_);
  return dropped_;
}

}  // namespace hil::scope
