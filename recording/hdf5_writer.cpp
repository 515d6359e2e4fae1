#include "recording/hdf5_writer.hpp"

#include <algorithm>
#include <cstring>
#include <hdf5.h>

namespace hil::recording {
namespace {

hid_t file_type(ColumnType t) {
  switch (t) {
    case ColumnType::kInt64:
      return H5T_STD_I64LE;
    case ColumnType::kUint64:
      return H5T_STD_U64LE;
    case ColumnType::kFloat64:
      break;
  }
  return H5T_IEEE_F64LE;
}
hid_t memory_type(ColumnType t) {
  switch (t) {
    case ColumnType::kInt64:
      return H5T_NATIVE_INT64;
    case ColumnType::kUint64:
      return H5T_NATIVE_UINT64;
    case ColumnType::kFloat64:
      break;
  }
  return H5T_NATIVE_DOUBLE;
}
// A variable-length UTF-8 string attribute on an object.
bool string_attribute(hid_t object, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t a = H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = value.c_str();
  const bool ok = a >= 0 && H5Awrite(a, type, &p) >= 0;
  if (a >= 0) H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
  return ok;
}
// An extensible, chunked, compressed 1-D dataset of `type`, empty.
hid_t extensible(hid_t file, const std::string& name, hid_t type, hsize_t chunk_rows) {
  const hsize_t dims[1] = {0}, max[1] = {H5S_UNLIMITED}, chunk[1] = {chunk_rows};
  const hid_t space = H5Screate_simple(1, dims, max);
  const hid_t props = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(props, 1, chunk);
  H5Pset_shuffle(props);
  H5Pset_deflate(props, 4);
  const hid_t d = H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, props, H5P_DEFAULT);
  H5Pclose(props);
  H5Sclose(space);
  return d;
}
// Appends n elements at `at` of a 1-D dataset.
bool append(hid_t d, hid_t memory, hsize_t at, hsize_t n, const void* data) {
  const hsize_t size[1] = {at + n}, start[1] = {at}, count[1] = {n};
  if (H5Dset_extent(d, size) < 0) return false;
  const hid_t file_space = H5Dget_space(d);
  H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
  const hid_t memory_space = H5Screate_simple(1, count, nullptr);
  const bool ok = H5Dwrite(d, memory, memory_space, file_space, H5P_DEFAULT, data) >= 0;
  H5Sclose(memory_space);
  H5Sclose(file_space);
  return ok;
}

}  // namespace

Hdf5Writer::Hdf5Writer(std::int64_t file, std::string path, RecordLayout layout)
    : file_(file), path_(std::move(path)), layout_(std::move(layout)) {
  pending_.resize(layout_.columns.size());
  for (auto& p : pending_) p.reserve(kChunkRows);
}

Hdf5Writer::~Hdf5Writer() { (void)close({}); }

Expected<std::unique_ptr<Hdf5Writer>> Hdf5Writer::open(const std::string& path, RecordLayout layout,
                                                       const std::vector<Attachment>& at_start) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors come back as values, not printed
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) return fail("cannot write recording " + path + " (HDF5 could not create it)");
  std::unique_ptr<Hdf5Writer> w(new Hdf5Writer(f, path, std::move(layout)));
  bool ok = string_attribute(f, "stream", w->layout_.stream) &&
            string_attribute(f, "library", "ehs-hil") && string_attribute(f, "columns", [&] {
              std::string names;
              for (const auto& c : w->layout_.columns) names += (names.empty() ? "" : ",") + c.name;
              return names;
            }());
  for (const auto& c : w->layout_.columns) {
    const hid_t d = extensible(f, c.name, file_type(c.type), kChunkRows);
    ok = ok && d >= 0 && string_attribute(d, "unit", c.unit) &&
         string_attribute(d, "group", c.group);
    w->datasets_.push_back(d);
  }
  w->event_type_ = H5Tcreate(H5T_COMPOUND, sizeof(EventRow));
  const hid_t text = H5Tcopy(H5T_C_S1);
  H5Tset_size(text, sizeof(EventRow::text));
  H5Tinsert(w->event_type_, "t_s", HOFFSET(EventRow, t_s), H5T_NATIVE_DOUBLE);
  H5Tinsert(w->event_type_, "level", HOFFSET(EventRow, level), H5T_NATIVE_INT32);
  H5Tinsert(w->event_type_, "value", HOFFSET(EventRow, value), H5T_NATIVE_DOUBLE);
  H5Tinsert(w->event_type_, "text", HOFFSET(EventRow, text), text);
  H5Tclose(text);
  w->events_ = extensible(f, "events", w->event_type_, 64);
  ok = ok && w->events_ >= 0 && string_attribute(w->events_, "level", "0 info, 1 warn, 2 error");
  for (const auto& a : at_start) ok = ok && w->write_text(a);
  ok = ok && H5Fflush(f, H5F_SCOPE_GLOBAL) >= 0;
  if (!ok) return fail("cannot write recording " + path + " (HDF5 refused a dataset)");
  return w;
}

bool Hdf5Writer::write_text(const Attachment& a) {
  const std::string& dataset = a.key;
  const std::string& s = a.data;
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t d =
      H5Dcreate2(file_, dataset.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const char* p = s.c_str();
  bool ok = d >= 0 && H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, &p) >= 0;
  ok = ok && string_attribute(d, "media_type", a.media_type) && string_attribute(d, "file", a.name);
  if (d >= 0) H5Dclose(d);
  H5Sclose(space);
  H5Tclose(type);
  return ok;
}

void Hdf5Writer::record(const std::uint64_t* words) {
  if (closed_) return;
  for (std::size_t i = 0; i < pending_.size(); ++i) pending_[i].push_back(words[i]);
  if (pending_[0].size() >= kChunkRows) ok_ = append_rows() && ok_;
}

void Hdf5Writer::event(double t_s, int level, double value, const char* text) {
  if (closed_) return;
  EventRow e{t_s, level, value, {}};
  std::strncpy(e.text, text, sizeof e.text - 1);
  pending_events_.push_back(e);
}

bool Hdf5Writer::append_rows() {
  const hsize_t n = pending_.empty() ? 0 : pending_[0].size();
  if (n == 0) return true;
  bool ok = true;
  for (std::size_t i = 0; i < pending_.size(); ++i) {
    ok = ok &&
         append(datasets_[i], memory_type(layout_.columns[i].type), rows_, n, pending_[i].data());
    pending_[i].clear();
  }
  rows_ += n;
  return ok && H5Fflush(file_, H5F_SCOPE_GLOBAL) >= 0;
}

bool Hdf5Writer::append_events() {
  if (pending_events_.empty()) return true;
  const bool ok =
      append(events_, event_type_, events_written_, pending_events_.size(), pending_events_.data());
  events_written_ += pending_events_.size();
  pending_events_.clear();
  return ok;
}

void Hdf5Writer::flush() {
  if (closed_) return;
  // Rows wait for a whole chunk (a chunk written twice would be compressed twice); events go
  // now, since they are few.
  if (!pending_events_.empty())
    ok_ = append_events() && H5Fflush(file_, H5F_SCOPE_GLOBAL) >= 0 && ok_;
}

Expected<void> Hdf5Writer::close(const std::vector<Attachment>& attachments) {
  if (closed_) return {};
  closed_ = true;
  bool ok = ok_ && append_rows() && append_events();
  for (const auto& a : attachments) ok = ok && write_text(a);
  for (const hid_t d : datasets_) {
    if (d >= 0) H5Dclose(d);
  }
  if (events_ >= 0) H5Dclose(events_);
  if (event_type_ >= 0) H5Tclose(event_type_);
  ok = H5Fclose(file_) >= 0 && ok;
  if (!ok) return fail("cannot write recording " + path_ + " (HDF5 write failed)");
  return {};
}

}  // namespace hil::recording
