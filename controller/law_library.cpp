#include "controller/law_library.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <dlfcn.h>
#include <filesystem>
#include <map>
#include <mutex>

#include "controller/law_registry.hpp"
#include "controller/law_wiring.hpp"

namespace hil::control {
namespace {

namespace fs = std::filesystem;

// A key or law name: a TOML bare key the rig can also use as a column name.
bool is_identifier(const char* s) {
  if (s == nullptr || *s == '\0' || std::strlen(s) > 40) return false;
  if (!(*s >= 'a' && *s <= 'z')) return false;
  for (const char* p = s; *p != '\0'; ++p) {
    if (!((*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '_')) return false;
  }
  return true;
}

std::string text_of(const char* s) { return s == nullptr ? std::string("(null)") : s; }

}  // namespace

bool is_reserved_law_name(const std::string& name) {
  // The rig's own laws' sections, and the rest of [controller]'s.
  ControlMode mode{};
  if (builtin_mode(name, mode)) return true;
  static const std::vector<std::string> sections = {
      "law",           "timing",         "guard",       "valve",  "reference", "excitation",
      "theta_initial", "identification", "law_library", "period", "switch"};
  for (const auto& s : sections) {
    if (s == name) return true;
  }
  return false;
}

std::string own_laws_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "lib/ehs_hil/laws";
  return (exe.parent_path().parent_path() / "lib" / "ehs_hil" / "laws").string();
}

std::string law_library_path(const std::string& name, const std::string& library,
                             const std::string& base_dir) {
  if (library.empty()) return (fs::path(own_laws_dir()) / ("lib" + name + ".so")).string();
  const fs::path p(library);
  if (p.is_absolute() || base_dir.empty()) return p.string();
  return (fs::path(base_dir) / p).lexically_normal().string();
}

Expected<void> check_description(const LawDescription& d, const std::string& where) {
  const auto refuse = [&](const std::string& what) -> Expected<void> {
    return Error{where + ": " + what, false, "controller.law_library"};
  };
  if (d.abi_version != kLawAbiVersion) {
    // Version 1 differs only by the signals a law may name (version 2 adds them; a law that
    // names none reads the paper's five): its source rebuilds unchanged.
    return refuse("built for law ABI version " + std::to_string(d.abi_version) +
                  ", this rig has version " + std::to_string(kLawAbiVersion) +
                  " (rebuild the law against this rig's headers" +
                  (d.abi_version == 1 ? std::string("; a version-1 law's source builds unchanged")
                                      : std::string()) +
                  ")");
  }
  if (d.input_size != sizeof(LawInput) || d.context_size != sizeof(LawContext) ||
      d.key_size != sizeof(LawKey)) {
    return refuse("built with other law headers (struct sizes differ; rebuild the law)");
  }
  if (!is_identifier(d.name)) {
    return refuse("law name '" + text_of(d.name) + "' is not a lower-case identifier");
  }
  if (d.summary == nullptr) return refuse("law '" + text_of(d.name) + "' has no summary");
  if (d.create == nullptr || d.destroy == nullptr) {
    return refuse("law '" + text_of(d.name) + "' has no create/destroy function");
  }
  if (d.keys.size() > static_cast<std::size_t>(kMaxLawKeys) ||
      (d.keys.data() == nullptr && !d.keys.empty())) {
    return refuse("law '" + text_of(d.name) + "' declares " + std::to_string(d.keys.size()) +
                  " keys (at most " + std::to_string(kMaxLawKeys) + ")");
  }
  for (std::size_t i = 0; i < d.keys.size(); ++i) {
    const LawKey& k = d.keys[i];
    const std::string which = "law '" + text_of(d.name) + "' key " + std::to_string(i);
    if (!is_identifier(k.name))
      return refuse(which + ": '" + text_of(k.name) + "' is not a lower-case identifier");
    for (std::size_t j = 0; j < i; ++j) {
      if (std::strcmp(d.keys[j].name, k.name) == 0)
        return refuse(which + ": '" + k.name + "' declared twice");
    }
    if (k.kind != KeyKind::kNumber && k.kind != KeyKind::kText && k.kind != KeyKind::kPath) {
      return refuse(which + " '" + k.name + "': an unknown kind");
    }
    if (k.kind != KeyKind::kNumber && (k.live || k.integer)) {
      return refuse(which + " '" + k.name + "': a string key is neither live nor an integer");
    }
    if (k.kind == KeyKind::kNumber &&
        !(std::isfinite(k.min) && std::isfinite(k.max) && k.min <= k.max &&
          std::isfinite(k.initial) && k.initial >= k.min && k.initial <= k.max)) {
      return refuse(which + " '" + k.name +
                    "': the range must be finite and hold the initial value");
    }
    if (k.help == nullptr) return refuse(which + " '" + k.name + "' has no help text");
  }
  if (d.signal_names.size() > static_cast<std::size_t>(kMaxLawSignals) ||
      (d.signal_names.data() == nullptr && !d.signal_names.empty())) {
    return refuse("law '" + text_of(d.name) + "' names " + std::to_string(d.signal_names.size()) +
                  " signals (at most " + std::to_string(kMaxLawSignals) + ")");
  }
  for (const char* s : d.signal_names) {
    if (!is_identifier(s)) {
      return refuse("law '" + text_of(d.name) + "' signal '" + text_of(s) +
                    "' is not a lower-case identifier");
    }
  }
  if (auto ok = check_claims(d); !ok) {
    return refuse(ok.error().message);
  }
  if (d.needs.reference != nullptr &&
      std::none_of(d.signal_names.begin(), d.signal_names.end(),
                   [&](const char* n) { return std::strcmp(n, d.needs.reference) == 0; })) {
    return refuse("law '" + text_of(d.name) + "': its reference '" + text_of(d.needs.reference) +
                  "' is not one of its signals");
  }
  if (d.needs.output != nullptr) {
    const auto reads = reads_of(d.needs);
    if (std::none_of(reads.begin(), reads.end(), [&](const SignalClaim& c) {
          return std::strcmp(c.name, d.needs.output) == 0;
        })) {
      return refuse("law '" + text_of(d.name) + "': its output '" + text_of(d.needs.output) +
                    "' is not a signal it reads");
    }
  }
  return {};
}

namespace {
// The refusal entry point of each description loaded from a library (load_law fills it).
std::mutex g_refusal_mutex;
std::map<const LawDescription*, LawRefusalEntryPoint> g_refusals;
}  // namespace

std::string law_refusal(const LawDescription& d) {
  LawRefusalEntryPoint get = nullptr;
  {
    const std::lock_guard<std::mutex> lock(g_refusal_mutex);
    if (auto it = g_refusals.find(&d); it != g_refusals.end()) get = it->second;
  }
  const char* why = get != nullptr ? get() : nullptr;
  // The library's own buffer: bounded before it is trusted as a C string.
  if (why == nullptr) return "";
  const std::size_t n = strnlen(why, 512);
  return std::string(why, n);
}

Expected<const LawDescription*> load_law(const std::string& name, const std::string& path) {
  const auto refuse = [&](const std::string& what) -> Expected<const LawDescription*> {
    return Error{"controller.law_library '" + path + "': " + what, false, "controller.law_library"};
  };
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    return refuse("no such file (law '" + name + "'; the rig's own laws: " + builtin_law_list() +
                  ")");
  }
  // One handle per path, never closed: a law's code must outlive every object it made.
  static std::mutex m;
  static std::map<std::string, void*> handles;
  const std::lock_guard<std::mutex> lock(m);
  void*& handle = handles[fs::weakly_canonical(path, ec).string()];
  if (handle == nullptr) {
    dlerror();
    handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = dlerror();
      return refuse(std::string("cannot load: ") + (why != nullptr ? why : "unknown error"));
    }
  }
  dlerror();
  void* entry = dlsym(handle, kLawEntryPoint);
  if (entry == nullptr) {
    return refuse(std::string("has no symbol '") + kLawEntryPoint +
                  "' (export the law with HIL_EXPORT_LAW)");
  }
  LawEntryPoint get = nullptr;
  static_assert(sizeof(get) == sizeof(entry));
  std::memcpy(&get, &entry, sizeof(get));  // dlsym's object pointer is the function's address
  const LawDescription* d = get();
  if (d == nullptr) return refuse(std::string(kLawEntryPoint) + "() returned no description");
  if (auto ok = check_description(*d, "controller.law_library '" + path + "'"); !ok)
    return ok.error();
  if (name != d->name) {
    return refuse("holds law '" + std::string(d->name) + "', not '" + name + "' (controller.law)");
  }
  if (void* r = dlsym(handle, kLawRefusalEntryPoint); r != nullptr) {
    LawRefusalEntryPoint why = nullptr;
    std::memcpy(&why, &r, sizeof(why));
    const std::lock_guard<std::mutex> lock2(g_refusal_mutex);
    g_refusals[d] = why;
  }
  return d;
}

}  // namespace hil::control
