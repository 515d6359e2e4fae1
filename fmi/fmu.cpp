#include "fmi/fmu.hpp"

#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <dlfcn.h>
#include <filesystem>
#include <map>
#include <mutex>

namespace hil::fmi {
namespace {

constexpr const char* kDescriptionEntry = "modelDescription.xml";

void* alloc_memory(std::size_t n, std::size_t size) { return std::calloc(n, size); }
void free_memory(void* p) { std::free(p); }

// The logger the FMU calls: formats into the instance's ring (no I/O).
void log_message(fmi2ComponentEnvironment env, fmi2String, fmi2Status status, fmi2String category,
                 fmi2String message, ...) {
  if (env == nullptr || message == nullptr) return;
  char text[sizeof(FmuMessage::text)];
  va_list args;
  va_start(args, message);
  std::vsnprintf(text, sizeof(text), message, args);
  va_end(args);
  static_cast<FmuLog*>(env)->add(status, category, text);
}

std::string where_of(const std::string& path) { return "FMU '" + path + "'"; }

}  // namespace

const char* status_name(fmi2Status s) noexcept {
  switch (s) {
    case fmi2OK:
      return "fmi2OK";
    case fmi2Warning:
      return "fmi2Warning";
    case fmi2Discard:
      return "fmi2Discard";
    case fmi2Error:
      return "fmi2Error";
    case fmi2Fatal:
      return "fmi2Fatal";
    case fmi2Pending:
      return "fmi2Pending";
  }
  return "an unknown status";
}

Expected<ModelDescription> read_model_description(const std::string& fmu_path) {
  auto xml = read_zip_entry(fmu_path, kDescriptionEntry, kMaxDescriptionBytes);
  if (!xml) return xml.error();
  return parse_model_description(*xml, where_of(fmu_path) + ": " + kDescriptionEntry);
}

Expected<const Variable*> check_start_value(const ModelDescription& md, const std::string& name,
                                            const StartValue& v, const std::string& key) {
  const Variable* var = md.find(name);
  if (var == nullptr) {
    return fail_key(key, "the FMU '" + md.model_name + "' has no variable '" + name + "'");
  }
  if (var->causality != Causality::kParameter && var->causality != Causality::kInput) {
    return fail_key(key, "variable '" + name + "' is " + causality_name(var->causality) +
                             ", not a parameter or an input: it cannot be set");
  }
  if (var->variability == Variability::kConstant) {
    return fail_key(key, "variable '" + name + "' is a constant");
  }
  const bool ok = std::visit(
      [&](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, double>) return var->type == VarType::kReal;
        if constexpr (std::is_same_v<T, long long>) {
          return var->type == VarType::kReal || var->type == VarType::kInteger ||
                 var->type == VarType::kEnumeration;
        }
        if constexpr (std::is_same_v<T, bool>) return var->type == VarType::kBoolean;
        if constexpr (std::is_same_v<T, std::string>) return var->type == VarType::kString;
        return false;
      },
      v);
  if (!ok) {
    static constexpr const char* kGiven[] = {"a number", "an integer", "a boolean", "a string"};
    return fail_key(key, "variable '" + name + "' is " + type_name(var->type) + "; the value is " +
                             kGiven[v.index()]);
  }
  return var;
}

Expected<const Variable*> check_real_signal(const ModelDescription& md, const std::string& name,
                                            Causality wanted, const std::string& key) {
  const Variable* var = md.find(name);
  if (var == nullptr) {
    // Say what the FMU has of what was wanted: a default name the user never typed is no help.
    std::string have;
    for (const Variable& v : md.variables) {
      if (v.type == VarType::kReal && v.causality == wanted)
        have += (have.empty() ? "" : ", ") + v.name;
    }
    const std::string kind = std::string("Real ") + causality_name(wanted);
    return fail_key(key, "the FMU '" + md.model_name + "' has no " + kind + " '" + name + "'" +
                             (have.empty() ? " (it has no " + kind + " at all)"
                                           : " (its " + kind + "s: " + have + ")"));
  }
  if (var->type != VarType::kReal) {
    return fail_key(key, "variable '" + name + "' is " + type_name(var->type) + ", not Real");
  }
  const bool readable = wanted == Causality::kOutput && var->causality != Causality::kInput;
  if (var->causality != wanted && !readable) {
    return fail_key(key, "variable '" + name + "' is " + causality_name(var->causality) +
                             ", not an " + causality_name(wanted));
  }
  return var;
}

Fmu::~Fmu() {
  if (handle_ != nullptr) dlclose(handle_);
}

std::string Fmu::resource_uri() const { return "file://" + unpacked_.dir() + "/resources"; }

namespace {
std::atomic<std::size_t> g_opened{0};
}  // namespace

std::size_t opened_count() noexcept { return g_opened.load(); }

Expected<std::shared_ptr<const Fmu>> Fmu::open(const std::string& path) {
  ++g_opened;
  auto md = read_model_description(path);
  if (!md) return md.error();
  auto unpacked = unpack_zip(path);
  if (!unpacked) return unpacked.error();
  std::shared_ptr<Fmu> f(new Fmu());
  f->path_ = path;
  f->md_ = std::move(*md);
  f->unpacked_ = std::move(*unpacked);
  const std::string rel = "binaries/linux64/" + f->md_.model_identifier + ".so";
  const std::string so = f->unpacked_.dir() + "/" + rel;
  if (!std::filesystem::is_regular_file(so)) {
    std::string platforms;
    std::error_code ec;
    for (const auto& e :
         std::filesystem::directory_iterator(f->unpacked_.dir() + "/binaries", ec)) {
      platforms += (platforms.empty() ? "" : ", ") + e.path().filename().string();
    }
    return fail(where_of(path) + ": no " + rel +
                " (binaries for: " + (platforms.empty() ? std::string("none") : platforms) + ")");
  }
  f->handle_ = dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (f->handle_ == nullptr) {
    const char* why = dlerror();
    return fail(where_of(path) + ": cannot load " + rel + ": " + (why != nullptr ? why : "?"));
  }
  std::string missing;
  const auto resolve = [&](auto*& fn, const char* name) {
    fn = reinterpret_cast<std::remove_reference_t<decltype(fn)>>(dlsym(f->handle_, name));
    if (fn == nullptr) missing += (missing.empty() ? "" : ", ") + std::string(name);
  };
  Functions& fn = f->fn_;
  resolve(fn.get_types_platform, "fmi2GetTypesPlatform");
  resolve(fn.get_version, "fmi2GetVersion");
  resolve(fn.instantiate, "fmi2Instantiate");
  resolve(fn.free_instance, "fmi2FreeInstance");
  resolve(fn.setup_experiment, "fmi2SetupExperiment");
  resolve(fn.enter_initialization_mode, "fmi2EnterInitializationMode");
  resolve(fn.exit_initialization_mode, "fmi2ExitInitializationMode");
  resolve(fn.terminate, "fmi2Terminate");
  resolve(fn.get_real, "fmi2GetReal");
  resolve(fn.set_real, "fmi2SetReal");
  resolve(fn.set_integer, "fmi2SetInteger");
  resolve(fn.set_boolean, "fmi2SetBoolean");
  resolve(fn.set_string, "fmi2SetString");
  resolve(fn.do_step, "fmi2DoStep");
  if (!missing.empty()) {
    return fail(where_of(path) + ": " + rel + " lacks the FMI 2.0 function(s) " + missing);
  }
  const char* platform = fn.get_types_platform();
  if (platform == nullptr || std::strcmp(platform, "default") != 0) {
    return fail(where_of(path) + ": fmi2GetTypesPlatform() is '" +
                (platform != nullptr ? platform : "null") + "', not 'default'");
  }
  const char* version = fn.get_version();
  if (version == nullptr || std::strcmp(version, "2.0") != 0) {
    return fail(where_of(path) + ": the binary's fmi2GetVersion() is '" +
                (version != nullptr ? version : "null") + "', not '2.0'");
  }
  return std::shared_ptr<const Fmu>(std::move(f));
}

void FmuLog::add(fmi2Status status, const char* category, const char* text) noexcept {
  if (head_ - tail_ >= kCapacity) {
    ++dropped_;
    return;
  }
  FmuMessage& m = ring_[head_ % kCapacity];
  m.status = status;
  // "category: text", truncated to fit (a bounded copy, always terminated).
  std::size_t n = 0;
  const auto put = [&](const char* s) {
    for (; s != nullptr && *s != '\0' && n + 1 < sizeof(m.text); ++s) m.text[n++] = *s;
  };
  if (category != nullptr && *category != '\0') {
    put(category);
    put(": ");
  }
  put(text);
  m.text[n] = '\0';
  ++head_;
}

bool FmuLog::pop(FmuMessage& out) noexcept {
  if (tail_ == head_) return false;
  out = ring_[tail_++ % kCapacity];
  return true;
}

std::string FmuLog::held() const {
  std::string s;
  for (std::uint64_t i = tail_; i < head_; ++i) {
    const FmuMessage& m = ring_[i % kCapacity];
    s += std::string("\n  FMU log (") + status_name(m.status) + "): " + m.text;
  }
  return s;
}

Expected<std::unique_ptr<FmuInstance>> FmuInstance::create(std::shared_ptr<const Fmu> fmu,
                                                           const std::string& instance_name) {
  std::unique_ptr<FmuInstance> in(new FmuInstance());
  in->fmu_ = std::move(fmu);
  in->fn_ = in->fmu_->functions();
  in->callbacks_ = {log_message, alloc_memory, free_memory, nullptr, &in->log_};
  const ModelDescription& md = in->fmu_->description();
  const std::string resources = in->fmu_->resource_uri();
  in->c_ = in->fn_.instantiate(instance_name.c_str(), fmi2CoSimulation, md.guid.c_str(),
                               resources.c_str(), &in->callbacks_, fmi2False, fmi2False);
  if (in->c_ == nullptr) {
    return fail(where_of(in->fmu_->path()) + ": fmi2Instantiate refused (GUID " + md.guid +
                " of its modelDescription.xml)" + in->log_.held());
  }
  return in;
}

FmuInstance::~FmuInstance() {
  if (c_ == nullptr) return;
  if (initialized_ && !failed_) fn_.terminate(c_);
  fn_.free_instance(c_);
}

Error FmuInstance::error_of(const std::string& call, fmi2Status st) const {
  return fail(where_of(fmu_->path()) + ": " + call + " returned " + status_name(st) + log_.held());
}

Expected<void> FmuInstance::enter_initialization(double start_time_s) {
  fmi2Status st = fn_.setup_experiment(c_, fmi2False, 0.0, start_time_s, fmi2False, 0.0);
  if (st > fmi2Warning) return error_of("fmi2SetupExperiment", st);
  st = fn_.enter_initialization_mode(c_);
  if (st > fmi2Warning) return error_of("fmi2EnterInitializationMode", st);
  return {};
}

Expected<void> FmuInstance::set_start(const Variable& v, const StartValue& value) {
  const fmi2ValueReference vr = v.value_reference;
  fmi2Status st = fmi2Error;
  if (const auto* d = std::get_if<double>(&value)) {
    st = fn_.set_real(c_, &vr, 1, d);
  } else if (const auto* i = std::get_if<long long>(&value)) {
    if (v.type == VarType::kReal) {
      const double x = static_cast<double>(*i);
      st = fn_.set_real(c_, &vr, 1, &x);
    } else {
      const fmi2Integer x = static_cast<fmi2Integer>(*i);
      st = fn_.set_integer(c_, &vr, 1, &x);
    }
  } else if (const auto* b = std::get_if<bool>(&value)) {
    const fmi2Boolean x = *b ? fmi2True : fmi2False;
    st = fn_.set_boolean(c_, &vr, 1, &x);
  } else if (const auto* s = std::get_if<std::string>(&value)) {
    const fmi2String x = s->c_str();
    st = fn_.set_string(c_, &vr, 1, &x);
  }
  if (st > fmi2Warning) return error_of("setting '" + v.name + "'", st);
  return {};
}

Expected<std::shared_ptr<const Fmu>> open_fmu(const std::string& path, const std::string& guid,
                                              const std::string& guid_key) {
  // Once per process while anything holds it: the loader opens it, and the configuration
  // resolved again (a live change) or the process that runs it finds the same one, as long as
  // the file has not changed.
  static std::mutex m;
  static std::map<std::string, std::pair<std::weak_ptr<const Fmu>, std::string>> opened;
  std::error_code ec;
  const std::string at = std::filesystem::weakly_canonical(path, ec).string();
  const auto when = std::filesystem::last_write_time(path, ec);
  const std::string stamp = ec ? std::string()
                               : std::to_string(when.time_since_epoch().count()) + "/" +
                                     std::to_string(std::filesystem::file_size(path, ec));
  std::shared_ptr<const Fmu> fmu;
  {
    const std::lock_guard<std::mutex> lock(m);
    if (auto it = opened.find(at); it != opened.end() && it->second.second == stamp) {
      fmu = it->second.first.lock();
    }
  }
  if (!fmu) {
    auto made = Fmu::open(path);
    if (!made) return made.error();
    fmu = *made;
    const std::lock_guard<std::mutex> lock(m);
    opened[at] = {fmu, stamp};
  }
  const std::string& has = fmu->description().guid;
  if (!guid.empty() && guid != has) {
    return fail_key(
        guid_key, "the FMU '" + path + "' has GUID " + has + ", the configuration expects " + guid);
  }
  return fmu;
}

Expected<std::unique_ptr<FmuInstance>> start_instance(
    std::shared_ptr<const Fmu> fmu, const std::string& instance_name,
    const std::vector<std::pair<const Variable*, StartValue>>& starts) {
  auto in = FmuInstance::create(std::move(fmu), instance_name);
  if (!in) return in.error();
  if (auto ok = (*in)->enter_initialization(0.0); !ok) return ok.error();
  for (const auto& [var, value] : starts) {
    if (auto ok = (*in)->set_start(*var, value); !ok) return ok.error();
  }
  return in;
}

Expected<void> FmuInstance::exit_initialization() {
  const fmi2Status st = fn_.exit_initialization_mode(c_);
  if (st > fmi2Warning) return error_of("fmi2ExitInitializationMode", st);
  initialized_ = true;
  return {};
}

}  // namespace hil::fmi
