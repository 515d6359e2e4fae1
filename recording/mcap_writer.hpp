#pragma once
// An MCAP file (mcap.dev/spec) of one record stream, written by the recorder's drain: one
// channel per signal group, each a ROS 2 message definition (ros2msg: a field per column,
// its unit in the field's comment) encoded as little-endian CDR, so that Foxglove, Lichtblick
// and PlotJuggler decode it; the events on a channel of JSON messages; the columns' units and
// groups as metadata; the resolved configuration at the start and the summary at the end as
// attachments. Messages go in zstd-compressed chunks, each followed by its message indexes and
// listed in the summary, so that a viewer seeks. A chunk is cut when it reaches chunk_bytes or
// is older than max_chunk_age_s: a process killed by SIGKILL leaves a file whose chunks up to
// the last one cut read linearly (what was lost: at most the open chunk's records).
#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "recording/record_layout.hpp"

namespace hil::recording {

enum class Compression : std::uint8_t { kNone, kZstd };

struct McapOptions {
  Compression compression = Compression::kZstd;
  std::size_t chunk_bytes = std::size_t{1} << 20;  ///< uncompressed
  double max_chunk_age_s = 1.0;                    ///< wall time a chunk stays open at most
  /// Message indexes after each chunk: 16 bytes a message, uncompressed (with 7 groups at
  /// 1 kHz, more than the compressed chunks), but the indexed readers (@mcap/core's among
  /// them) need them to read a chunk at all.
  bool message_indexes = true;
  std::string library = "ehs-hil";
};

class McapWriter final : public RecordSink {
 public:
  /// @nonrt Creates the file (an error names it) and writes the header, the schemas and
  /// channels, the columns' metadata and the configuration.
  static Expected<std::unique_ptr<McapWriter>> open(const std::string& path, RecordLayout layout,
                                                    const McapOptions& options,
                                                    const std::vector<Attachment>& at_start);
  ~McapWriter() override;
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  void record(const std::uint64_t* words) override;
  void event(double t_s, int level, double value, const char* text) override;
  void flush() override;
  Expected<void> close(const std::vector<Attachment>& attachments) override;
  [[nodiscard]] const std::string& path() const override { return path_; }

  /// A group's schema name: ehs_hil/msg/<Stream><Group><suffix>.
  static std::string schema_name(const std::string& stream, const std::string& group,
                                 const std::string& suffix = "");
  /// The message definition of a group (ros2msg), as written in its schema.
  static std::string group_definition(const RecordLayout& layout, const std::string& group);
  /// The events' channel's JSON schema (t_s, level, value, text).
  static const char* event_schema() noexcept;

 private:
  struct Channel {
    std::uint16_t id = 0;
    std::string topic;
    std::vector<std::uint32_t> columns;  ///< indices into the layout
    std::uint64_t count = 0;
  };
  struct IndexEntry {
    std::uint64_t log_time, offset;
  };
  struct ChunkInfo {
    std::uint64_t start_time, end_time, offset, length, index_length, compressed, uncompressed;
    std::vector<std::pair<std::uint16_t, std::uint64_t>> index_offsets;
  };
  McapWriter(std::FILE* f, std::string path, RecordLayout layout, const McapOptions& options);
  void put_message(Channel& c, std::uint64_t log_time, const std::string& data);
  void cut_chunk();
  std::uint64_t write_record(std::uint8_t op, const std::string& content);
  void write_attachment(const Attachment& a);
  std::string schema_record(std::size_t i) const;
  std::string channel_record(std::size_t i) const;

  std::FILE* file_;
  std::string path_;
  RecordLayout layout_;
  McapOptions options_;
  std::uint64_t offset_ = 0;  // bytes written so far
  std::vector<std::string> schema_names_, schema_data_, schema_encodings_;
  std::vector<Channel> channels_;  // the groups' channels, then the events' (last)
  std::string chunk_;              // the open chunk's records, uncompressed
  std::vector<std::vector<IndexEntry>> chunk_index_;  // per channel
  std::uint64_t chunk_start_ = 0, chunk_end_ = 0;
  std::int64_t chunk_opened_ns_ = 0;
  std::vector<ChunkInfo> chunks_;
  struct AttachmentInfo {
    std::uint64_t offset, length, log_time, size;
    std::string name, media_type;
  };
  std::vector<AttachmentInfo> attachments_;
  std::vector<std::string> chunk_compression_;  // per chunk: "zstd" or ""
  std::uint64_t metadata_offset_ = 0, metadata_length_ = 0;
  std::uint64_t messages_ = 0, first_time_ = 0, last_time_ = 0;
  std::string message_;  // a reused buffer
  bool closed_ = false;
};

}  // namespace hil::recording
