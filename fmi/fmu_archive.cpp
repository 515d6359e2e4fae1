#include "fmi/fmu_archive.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <fcntl.h>
#include <filesystem>
#include <memory>
#include <system_error>
#include <vector>
#include <zip.h>

namespace hil::fmi {
namespace {

using ZipPtr = std::unique_ptr<zip_t, decltype(&zip_discard)>;
using ZipFilePtr = std::unique_ptr<zip_file_t, decltype(&zip_fclose)>;

Expected<ZipPtr> open_zip(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    return fail("FMU '" + path + "': is a directory, not an .fmu archive (a zip file)");
  }
  if (!std::filesystem::is_regular_file(path, ec)) return fail("FMU '" + path + "': no such file");
  int err = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_RDONLY, &err);
  if (z == nullptr) {
    zip_error_t ze;
    zip_error_init_with_code(&ze, err);
    std::string what = zip_error_strerror(&ze);
    zip_error_fini(&ze);
    return fail("FMU '" + path + "': not a zip archive (" + what + ")");
  }
  return ZipPtr(z, &zip_discard);
}

// Reads entry i (its stat already checked against the cap) into out.
Expected<void> read_index(zip_t* z, zip_uint64_t i, std::size_t size, const std::string& what,
                          std::string& out) {
  ZipFilePtr f(zip_fopen_index(z, i, 0), &zip_fclose);
  if (!f) return fail(what + ": cannot read (" + zip_strerror(z) + ")");
  out.resize(size);
  std::size_t got = 0;
  while (got < size) {
    const zip_int64_t n = zip_fread(f.get(), out.data() + got, size - got);
    if (n <= 0) return fail(what + ": truncated or corrupt");
    got += static_cast<std::size_t>(n);
  }
  return {};
}

// An entry name that stays inside the directory: relative, no "..", no empty parts.
bool safe_entry_name(const std::string& n) {
  if (n.empty() || n.front() == '/' || n.find('\\') != std::string::npos ||
      n.find('\0') != std::string::npos) {
    return false;
  }
  std::size_t start = 0;
  while (start <= n.size()) {
    const std::size_t end = n.find('/', start);
    const std::string part = n.substr(start, end == std::string::npos ? end : end - start);
    if (part == "..") return false;
    if (end == std::string::npos) break;
    start = end + 1;
  }
  return true;
}

}  // namespace

Expected<std::string> read_zip_entry(const std::string& zip_path, const std::string& entry,
                                     std::size_t max_bytes) {
  auto z = open_zip(zip_path);
  if (!z) return z.error();
  const zip_int64_t i = zip_name_locate(z->get(), entry.c_str(), 0);
  if (i < 0) return fail("FMU '" + zip_path + "': no " + entry + " in the archive");
  zip_stat_t st;
  zip_stat_init(&st);
  if (zip_stat_index(z->get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 ||
      (st.valid & ZIP_STAT_SIZE) == 0) {
    return fail("FMU '" + zip_path + "': " + entry + " has no size");
  }
  if (st.size > max_bytes) {
    return fail("FMU '" + zip_path + "': " + entry + " is larger than " +
                std::to_string(max_bytes) + " bytes");
  }
  std::string out;
  if (auto ok =
          read_index(z->get(), static_cast<zip_uint64_t>(i), static_cast<std::size_t>(st.size),
                     "FMU '" + zip_path + "': " + entry, out);
      !ok) {
    return ok.error();
  }
  return out;
}

UnpackedArchive& UnpackedArchive::operator=(UnpackedArchive&& o) noexcept {
  if (this != &o) {
    UnpackedArchive old(std::move(*this));
    dir_ = std::move(o.dir_);
    o.dir_.clear();
  }
  return *this;
}

UnpackedArchive::~UnpackedArchive() {
  if (dir_.empty()) return;
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);  // best effort: nothing to report to at destruction
}

Expected<UnpackedArchive> unpack_zip(const std::string& zip_path) {
  auto z = open_zip(zip_path);
  if (!z) return z.error();
  const char* tmp = std::getenv("TMPDIR");
  std::string templ =
      std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/ehs_hil_fmu.XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (mkdtemp(buf.data()) == nullptr) {  // mode 0700
    return fail("FMU '" + zip_path + "': cannot create a directory to unpack into (" + templ + ")");
  }
  UnpackedArchive out(buf.data());
  const zip_int64_t n = zip_get_num_entries(z->get(), 0);
  if (n < 0 || static_cast<std::size_t>(n) > kMaxEntries) {
    return fail("FMU '" + zip_path + "': more than " + std::to_string(kMaxEntries) + " entries");
  }
  std::size_t total = 0;
  std::string bytes;
  for (zip_int64_t i = 0; i < n; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(z->get(), static_cast<zip_uint64_t>(i), 0, &st) != 0 ||
        (st.valid & ZIP_STAT_NAME) == 0 || (st.valid & ZIP_STAT_SIZE) == 0) {
      return fail("FMU '" + zip_path + "': entry " + std::to_string(i) + " is corrupt");
    }
    const std::string name = st.name;
    if (!safe_entry_name(name)) {
      return fail("FMU '" + zip_path + "': entry '" + name + "' would unpack outside its folder");
    }
    const std::filesystem::path target = std::filesystem::path(out.dir()) / name;
    std::error_code ec;
    if (name.back() == '/') {
      std::filesystem::create_directories(target, ec);
      if (ec) return fail("FMU '" + zip_path + "': cannot create " + name + ": " + ec.message());
      continue;
    }
    total += static_cast<std::size_t>(st.size);
    if (st.size > kMaxUnpackedBytes || total > kMaxUnpackedBytes) {
      return fail("FMU '" + zip_path + "': unpacks to more than " +
                  std::to_string(kMaxUnpackedBytes >> 20) + " MB");
    }
    std::filesystem::create_directories(target.parent_path(), ec);
    if (ec) return fail("FMU '" + zip_path + "': cannot create folder for " + name);
    if (auto ok =
            read_index(z->get(), static_cast<zip_uint64_t>(i), static_cast<std::size_t>(st.size),
                       "FMU '" + zip_path + "': " + name, bytes);
        !ok) {
      return ok.error();
    }
    const int fd = ::open(target.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0700);
    if (fd < 0) return fail("FMU '" + zip_path + "': cannot write " + name);
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t w = ::write(fd, bytes.data() + done, bytes.size() - done);
      if (w <= 0) break;
      done += static_cast<std::size_t>(w);
    }
    ::close(fd);
    if (done != bytes.size()) return fail("FMU '" + zip_path + "': short write of " + name);
  }
  return out;
}

}  // namespace hil::fmi
