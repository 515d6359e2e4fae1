#pragma once
// An HDF5 file of one record stream, written by the recorder's drain: one 1-D dataset per
// column at the root, named as the CSV's column, with its unit, group and the stream as
// attributes; chunked (kChunkRows rows) and deflate-compressed; the resolved configuration and
// the summary as string datasets (/config, /summary); the events as a compound dataset
// (/events: t_s, level, value, text). Rows are appended a chunk at a time and the file flushed
// then. HDF5 1.10 without SWMR gives no guarantee for a killed writer's file: a run killed
// with SIGKILL may leave an HDF5 file no reader opens (its MCAP file reads to its last chunk).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "recording/record_layout.hpp"

namespace hil::recording {

class Hdf5Writer final : public RecordSink {
 public:
  static constexpr std::size_t kChunkRows = 4096;

  /// @nonrt Creates the file (an error names it), the datasets and the configuration's.
  static Expected<std::unique_ptr<Hdf5Writer>> open(const std::string& path, RecordLayout layout,
                                                    const std::vector<Attachment>& at_start);
  ~Hdf5Writer() override;
  Hdf5Writer(const Hdf5Writer&) = delete;
  Hdf5Writer& operator=(const Hdf5Writer&) = delete;

  void record(const std::uint64_t* words) override;
  void event(double t_s, int level, double value, const char* text) override;
  void flush() override;
  Expected<void> close(const std::vector<Attachment>& attachments) override;
  [[nodiscard]] const std::string& path() const override { return path_; }

 private:
  struct EventRow {
    double t_s;
    std::int32_t level;
    double value;
    char text[96];
  };
  Hdf5Writer(std::int64_t file, std::string path, RecordLayout layout);
  bool append_rows();
  bool append_events();
  bool write_text(const Attachment& a);

  std::int64_t file_;  // hid_t
  std::string path_;
  RecordLayout layout_;
  std::vector<std::int64_t> datasets_;               // hid_t per column
  std::vector<std::vector<std::uint64_t>> pending_;  // per column, rows not yet written
  std::vector<EventRow> pending_events_;
  std::int64_t events_ = -1, event_type_ = -1;
  std::uint64_t rows_ = 0, events_written_ = 0;
  bool ok_ = true, closed_ = false;
};

}  // namespace hil::recording
