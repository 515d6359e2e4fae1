#include "experiment/toml_reader.hpp"

#include <limits>
#include <sstream>

namespace hil::rig {
namespace {

const char* type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a number";
    case toml::node_type::boolean:
      return "a boolean";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date or time";
  }
}

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::string part;
  std::stringstream ss(key);
  while (std::getline(ss, part, '.')) parts.push_back(part);
  return parts;
}

}  // namespace

std::string location(const toml::node& n) {
  const auto& src = n.source();
  if (!src.path) return "";
  return *src.path + ":" + std::to_string(src.begin.line) + ": ";
}

void Section::error(const std::string& k, const std::string& what) const {
  const toml::node* n = t_.get(k);
  std::string loc = n ? location(*n) : "";
  if (loc.empty()) loc = location(t_);
  if (loc.empty()) loc = file_ + ": ";
  throw ConfigError(loc + "key '" + key_path(k) + "': " + what);
}

toml::node* Section::mark(const std::string& k) {
  used_.insert(k);
  return t_.get(k);
}

void Section::get(const std::string& k, double& v) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    t_.insert_or_assign(k, v);
  } else if (auto f = n->value_exact<double>()) {
    v = *f;
  } else if (auto i = n->value_exact<std::int64_t>()) {
    v = static_cast<double>(*i);
  } else {
    error(k, std::string("expected a number, got ") + type_name(*n));
  }
}

void Section::get(const std::string& k, long& v) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    t_.insert_or_assign(k, static_cast<std::int64_t>(v));
    return;
  }
  auto i = n->value_exact<std::int64_t>();
  if (!i) error(k, std::string("expected an integer, got ") + type_name(*n));
  v = static_cast<long>(*i);
}

void Section::get(const std::string& k, int& v) {
  long wide = v;
  get(k, wide);
  if (wide < std::numeric_limits<int>::min() || wide > std::numeric_limits<int>::max()) {
    error(k, std::to_string(wide) + " is out of range for an integer");
  }
  v = static_cast<int>(wide);
}

void Section::get(const std::string& k, std::uint64_t& v) {
  long wide = static_cast<long>(v);
  get(k, wide);
  if (wide < 0) error(k, std::to_string(wide) + " is out of range: must be >= 0");
  v = static_cast<std::uint64_t>(wide);
}

void Section::get(const std::string& k, bool& v) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    t_.insert_or_assign(k, v);
    return;
  }
  auto b = n->value_exact<bool>();
  if (!b) error(k, std::string("expected true or false, got ") + type_name(*n));
  v = *b;
}

void Section::get(const std::string& k, std::string& v) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    t_.insert_or_assign(k, v);
    return;
  }
  auto s = n->value_exact<std::string>();
  if (!s) error(k, std::string("expected a string, got ") + type_name(*n));
  v = *s;
}

void Section::get_strings(const std::string& k, std::vector<std::string>& v) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    toml::array a;
    for (const auto& s : v) a.push_back(s);
    t_.insert_or_assign(k, a);
    return;
  }
  auto* arr = n->as_array();
  if (arr == nullptr) error(k, "expected an array of strings");
  v.clear();
  for (auto& e : *arr) {
    auto s = e.value_exact<std::string>();
    if (!s) error(k, "expected an array of strings");
    v.push_back(*s);
  }
}

void Section::get(const std::string& k, std::optional<double>& v) {
  if (!has(k) && !v) {
    used_.insert(k);
    return;
  }
  double d = v.value_or(0.0);
  get(k, d);
  v = d;
}

void Section::get_numbers(const std::string& k, std::vector<double>& v, std::size_t count) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    toml::array a;
    for (double d : v) a.push_back(d);
    t_.insert_or_assign(k, a);
    return;
  }
  auto* arr = n->as_array();
  if (arr == nullptr || arr->size() != count) {
    error(k, "expected an array of " + std::to_string(count) + " numbers");
  }
  v.clear();
  for (auto& e : *arr) {
    auto f = e.value<double>();
    if (!f) error(k, "expected an array of numbers");
    v.push_back(*f);
  }
}

Section Section::sub(const std::string& k) {
  toml::node* n = mark(k);
  if (n == nullptr) {
    t_.insert_or_assign(k, toml::table{});
    n = t_.get(k);
  }
  if (n->as_table() == nullptr) error(k, std::string("expected a table, got ") + type_name(*n));
  return Section(*n->as_table(), key_path(k), file_);
}

toml::array* Section::array(const std::string& k, const std::string& expected) {
  toml::node* n = mark(k);
  if (n == nullptr) return nullptr;
  auto* arr = n->as_array();
  if (arr == nullptr) error(k, "expected " + expected);
  return arr;
}

void Section::finish() const {
  for (auto&& [key, node] : t_) {
    const std::string k(key.str());
    if (!used_.count(k)) {
      std::string loc = location(node);
      if (loc.empty()) loc = file_ + ": ";
      throw ConfigError(loc + "unknown key '" + key_path(k) + "'");
    }
  }
}

std::vector<std::string> Section::unread() const {
  std::vector<std::string> keys;
  for (auto&& [key, node] : t_) {
    if (!used_.count(std::string(key.str()))) keys.emplace_back(key.str());
  }
  return keys;
}

void check(const Expected<void>& r, const toml::table& root, const std::string& file) {
  if (r) return;
  std::string loc;
  const toml::node* n = &root;
  for (const auto& part : split_key(r.error().key)) {
    const toml::table* t = n->as_table();
    const toml::node* next = t ? t->get(part) : nullptr;
    if (next == nullptr) break;
    n = next;
    if (const std::string l = location(*n); !l.empty()) loc = l;
  }
  throw ConfigError((loc.empty() ? file + ": " : loc) + r.error().message);
}

void fill_missing(toml::table& dst, toml::table& src) {
  // Nodes are moved, not copied: a copy would lose the file and line that errors quote.
  for (auto&& [k, v] : src) {
    toml::node* existing = dst.get(k.str());
    if (existing == nullptr) {
      dst.insert(k, std::move(v));
    } else if (existing->is_table() && v.is_table()) {
      fill_missing(*existing->as_table(), *v.as_table());
    }
  }
}

toml::table parse_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw ConfigError(os.str());
  }
}

void apply_override(toml::table& root, const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw ConfigError("--set '" + text + "': expected section.key=value");
  }
  const std::string key = text.substr(0, eq);
  const std::string value = text.substr(eq + 1);
  toml::table parsed;
  try {
    parsed = toml::parse("v = " + value, std::string_view("--set " + key));
  } catch (const toml::parse_error&) {
    // A bare word is a string: --set controller.mode=pid.
    try {
      parsed = toml::parse("v = \"" + value + "\"", std::string_view("--set " + key));
    } catch (const toml::parse_error& e) {
      throw ConfigError("--set '" + text +
                        "': value is not valid TOML: " + std::string(e.description()));
    }
  }
  const std::vector<std::string> parts = split_key(key);
  toml::table* t = &root;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    if (parts[i].empty()) throw ConfigError("--set '" + text + "': empty key component");
    if (i + 1 == parts.size()) break;
    toml::node* n = t->get(parts[i]);
    if (n == nullptr) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table())
      throw ConfigError("--set '" + text + "': '" + parts[i] + "' is not a table");
    t = n->as_table();
  }
  if (key.back() == '.') throw ConfigError("--set '" + text + "': empty key component");
  t->insert_or_assign(parts.back(), std::move(*parsed.get("v")));
}

}  // namespace hil::rig
