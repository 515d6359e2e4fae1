#include "scope/scope_hub.hpp"

#include <chrono>
#include <thread>

#include "rig/json.hpp"
#include "scope/scope_options.hpp"

namespace hil::scope {

namespace {

// Rows of samples as a JSON array of arrays (non-finite values as null).
void rows_json(rig::Json& j, const char* key, const std::deque<std::vector<double>>& rows) {
  j.begin_array(key);
  for (const auto& row : rows) {
    j.begin_array();
    for (double v : row) j.value(nullptr, v);
    j.end_array();
  }
  j.end_array();
}

}  // namespace

void Outbox::push(std::string msg) {
  {
    std::lock_guard<std::mutex> l(m);
    if (queue.size() > kMaxQueued) queue.pop_front();
    queue.push_back(std::move(msg));
  }
  cv.notify_one();
}

Hub::Hub(std::string prefix, std::string instance)
    : prefix_(std::move(prefix)), instance_(std::move(instance)) {}

void Hub::run(const std::atomic<bool>& stop) {
  auto last_attach = std::chrono::steady_clock::time_point{};
  while (!stop.load()) {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_attach > std::chrono::milliseconds(500)) {
      attach();
      last_attach = now;
    }
    tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

std::shared_ptr<Outbox> Hub::join() {
  auto box = std::make_shared<Outbox>();
  std::lock_guard<std::mutex> l(m_);
  box->push(hello_locked());
  clients_.insert(box);
  return box;
}

void Hub::leave(const std::shared_ptr<Outbox>& box) {
  std::lock_guard<std::mutex> l(m_);
  clients_.erase(box);
}

void Hub::listen(const std::shared_ptr<HubListener>& listener) {
  std::lock_guard<std::mutex> l(m_);
  for (std::size_t r = 0; r < 2; ++r) {
    if (side_[r].reader) listener->columns(r, side_[r].reader->columns());
  }
  listeners_.insert(listener);
}

void Hub::unlisten(const std::shared_ptr<HubListener>& listener) {
  std::lock_guard<std::mutex> l(m_);
  listeners_.erase(listener);
}

std::string Hub::status() {
  std::lock_guard<std::mutex> l(m_);
  rig::Json j;
  j.begin_object().value("instance", instance_);
  for (std::size_t r = 0; r < 2; ++r) {
    const Side& s = side_[r];
    j.begin_object(kRoles[r])
        .value("attached", s.reader != nullptr)
        .value("samples", static_cast<unsigned long long>(s.total))
        .value("dropped", static_cast<unsigned long long>(s.reader ? s.reader->dropped() : 0))
        .value("generation", static_cast<unsigned long long>(s.generation))
        .end_object();
  }
  return j.value("clients", static_cast<unsigned long long>(clients_.size())).end_object().str();
}

// Opens a tap that appeared, drops one whose process has gone (the rig stopped).
void Hub::attach() {
  bool changed = false;
  std::lock_guard<std::mutex> l(m_);
  for (std::size_t r = 0; r < 2; ++r) {
    Side& s = side_[r];
    if (s.reader && !s.reader->writer_alive()) {
      s.reader.reset();
      changed = true;
    }
    // A tap whose process was killed stays until someone removes it: the scope does, too.
    if (!s.reader) (void)hil::rig::remove_stale_taps(prefix_, instance_);
    if (!s.reader) {
      auto rd =
          hil::rig::ScopeReader::open(hil::rig::scope_segment_name(prefix_, instance_, kRoles[r]));
      if (rd) {
        s.reader = std::move(*rd);
        s.history.clear();
        ++s.generation;
        changed = true;
      }
    }
  }
  if (!changed) return;
  broadcast_locked(hello_locked());
  for (const auto& listener : listeners_) {
    for (std::size_t r = 0; r < 2; ++r) {
      listener->columns(r,
                        side_[r].reader ? side_[r].reader->columns() : std::vector<std::string>{});
    }
  }
}

void Hub::tick() {
  std::lock_guard<std::mutex> l(m_);
  rig::Json j;
  j.begin_object().value("type", "data");
  bool any = false;
  for (std::size_t r = 0; r < 2; ++r) {
    Side& s = side_[r];
    std::vector<std::vector<double>> drained;
    if (s.reader) s.reader->drain(drained, hil::rig::kScopeDepth);
    s.total += drained.size();
    if (!drained.empty()) {
      for (const auto& listener : listeners_) listener->rows(r, drained);
    }
    std::deque<std::vector<double>> rows;
    for (auto& row : drained) {
      s.history.push_back(row);
      if (s.history.size() > kHistoryRows) s.history.pop_front();
      rows.push_back(std::move(row));
    }
    any = any || !rows.empty();
    rows_json(j, kRoles[r], rows);
  }
  if (any) broadcast_locked(j.end_object().str());
}

// Columns and the history of both sides: what a new or re-attached page starts from.
std::string Hub::hello_locked() const {
  rig::Json j;
  j.begin_object().value("type", "hello").value("instance", instance_);
  for (std::size_t r = 0; r < 2; ++r) {
    const Side& s = side_[r];
    j.begin_object(kRoles[r]).value("attached", s.reader != nullptr).begin_array("columns");
    if (s.reader) {
      for (const auto& c : s.reader->columns()) j.value(nullptr, c);
    }
    j.end_array();
    rows_json(j, "rows", s.history);
    j.end_object();
  }
  return j.end_object().str();
}

void Hub::broadcast_locked(const std::string& msg) {
  for (const auto& c : clients_) c->push(msg);
}

}  // namespace hil::scope
