#include "recording/mcap_writer.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <tuple>
#include <zlib.h>
#include <zstd.h>

#include "recording/mcap_format.hpp"

namespace hil::recording {
namespace {

using namespace mcap;  // the format's records and fields

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
}  // namespace

McapWriter::McapWriter(std::FILE* f, std::string path, RecordLayout layout,
                       const McapOptions& options)
    : file_(f), path_(std::move(path)), layout_(std::move(layout)), options_(options) {
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 16);
  const auto groups = layout_.groups();
  for (const auto& g : groups) {
    Channel c;
    c.id = static_cast<std::uint16_t>(channels_.size() + 1);
    c.topic = "/" + layout_.stream + "/" + g;
    for (std::size_t i = 0; i < layout_.columns.size(); ++i) {
      if (layout_.columns[i].group == g) c.columns.push_back(static_cast<std::uint32_t>(i));
    }
    schema_names_.push_back(schema_name(layout_.stream, g));
    schema_encodings_.push_back("ros2msg");
    schema_data_.push_back(group_definition(layout_, g));
    channels_.push_back(std::move(c));
  }
  Channel events;
  events.id = static_cast<std::uint16_t>(channels_.size() + 1);
  events.topic = "/" + layout_.stream + "/events";
  schema_names_.push_back("ehs_hil/Event");
  schema_encodings_.push_back("jsonschema");
  schema_data_.push_back(event_schema());
  channels_.push_back(std::move(events));
  chunk_index_.resize(channels_.size());
}

McapWriter::~McapWriter() { (void)close({}); }

std::string McapWriter::schema_record(std::size_t i) const {
  std::string s;
  put(s, static_cast<std::uint16_t>(i + 1));
  put_string(s, schema_names_[i]);
  put_string(s, schema_encodings_[i]);
  put_string(s, schema_data_[i]);
  return record_bytes(kSchema, s);
}

std::string McapWriter::channel_record(std::size_t i) const {
  const bool events = i + 1 == channels_.size();
  std::string c;
  put(c, channels_[i].id);
  put(c, static_cast<std::uint16_t>(i + 1));  // one schema per channel
  put_string(c, channels_[i].topic);
  put_string(c, events ? "json" : "cdr");
  put_map(c, {{"stream", layout_.stream}});
  return record_bytes(kChannel, c);
}

std::uint64_t McapWriter::write_record(std::uint8_t op, const std::string& content) {
  const std::string r = record_bytes(op, content);
  const std::uint64_t at = offset_;
  std::fwrite(r.data(), 1, r.size(), file_);
  offset_ += r.size();
  return at;
}

Expected<std::unique_ptr<McapWriter>> McapWriter::open(const std::string& path, RecordLayout layout,
                                                       const McapOptions& options,
                                                       const std::vector<Attachment>& at_start) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return fail("cannot write recording " + path + ": " + std::strerror(errno));
  std::unique_ptr<McapWriter> w(new McapWriter(f, path, std::move(layout), options));
  std::fwrite(kMagic, 1, kMagicSize, f);
  w->offset_ = kMagicSize;
  std::string header;
  put_string(header, "");  // no well-known profile: the rig's own messages
  put_string(header, options.library);
  w->write_record(kHeader, header);
  // Schemas and channels first, outside any chunk: a reader of a killed file has them.
  for (std::size_t i = 0; i < w->channels_.size(); ++i) {
    const std::string s = w->schema_record(i), c = w->channel_record(i);
    std::fwrite(s.data(), 1, s.size(), f);
    std::fwrite(c.data(), 1, c.size(), f);
    w->offset_ += s.size() + c.size();
  }
  std::vector<std::pair<std::string, std::string>> columns;
  for (const auto& c : w->layout_.columns) {
    columns.emplace_back(c.name, c.unit + ";" + c.group + ";" + ros2_type(c.type));
  }
  std::string meta;
  put_string(meta, "ehs_hil.columns");
  put_map(meta, columns);
  w->metadata_offset_ = w->write_record(kMetadata, meta);
  w->metadata_length_ = w->offset_ - w->metadata_offset_;
  for (const auto& a : at_start) w->write_attachment(a);
  std::fflush(f);
  if (std::ferror(f)) return fail("cannot write recording " + path + ": " + std::strerror(errno));
  return w;
}

void McapWriter::write_attachment(const Attachment& a) {
  const std::uint64_t t = last_time_;
  std::string r;
  put(r, t);
  put(r, std::uint64_t{0});
  put_string(r, a.name);
  put_string(r, a.media_type);
  put(r, static_cast<std::uint64_t>(a.data.size()));
  r += a.data;
  put(r, static_cast<std::uint32_t>(
             crc32(0, reinterpret_cast<const Bytef*>(r.data()), static_cast<uInt>(r.size()))));
  const std::uint64_t at = write_record(kAttachment, r);
  attachments_.push_back({at, offset_ - at, t, a.data.size(), a.name, a.media_type});
}

void McapWriter::put_message(Channel& c, std::uint64_t log_time, const std::string& data) {
  if (chunk_.empty()) {
    chunk_start_ = log_time;
    chunk_end_ = log_time;
    chunk_opened_ns_ = wall_ns();
  }
  chunk_start_ = std::min(chunk_start_, log_time);
  chunk_end_ = std::max(chunk_end_, log_time);
  if (options_.message_indexes) chunk_index_[c.id - 1].push_back({log_time, chunk_.size()});
  std::string m;
  put(m, c.id);
  put(m, static_cast<std::uint32_t>(c.count));
  put(m, log_time);
  put(m, log_time);
  m += data;
  chunk_ += record_bytes(kMessage, m);
  if (messages_ == 0) first_time_ = log_time;
  first_time_ = std::min(first_time_, log_time);
  last_time_ = std::max(last_time_, log_time);
  ++messages_;
  ++c.count;
}

void McapWriter::record(const std::uint64_t* words) {
  if (closed_) return;
  double t_s = 0.0;
  std::memcpy(&t_s, &words[layout_.time_column], sizeof t_s);
  const std::uint64_t log_time = nanoseconds(t_s);
  for (std::size_t i = 0; i + 1 < channels_.size(); ++i) {
    Channel& c = channels_[i];
    // CDR: the encapsulation header (CDR, little endian), then the fields; each is 8 bytes
    // and 8-aligned from the header's end, so there is no padding.
    message_.assign("\x00\x01\x00\x00", 4);
    for (const std::uint32_t col : c.columns) put(message_, words[col]);
    put_message(c, log_time, message_);
  }
  if (chunk_.size() >= options_.chunk_bytes) cut_chunk();
}

void McapWriter::flush() {
  if (closed_) return;
  if (!chunk_.empty() &&
      static_cast<double>(wall_ns() - chunk_opened_ns_) * 1e-9 >= options_.max_chunk_age_s) {
    cut_chunk();
  }
}

void McapWriter::cut_chunk() {
  if (chunk_.empty()) return;
  std::string compressed;
  const char* compression = "";
  if (options_.compression == Compression::kZstd) {
    compressed.resize(ZSTD_compressBound(chunk_.size()));
    const std::size_t n =
        ZSTD_compress(compressed.data(), compressed.size(), chunk_.data(), chunk_.size(), 3);
    if (ZSTD_isError(n) == 0) {
      compressed.resize(n);
      compression = "zstd";
    } else {
      compressed = chunk_;  // stored as it is: still a valid chunk
    }
  } else {
    compressed = chunk_;
  }
  std::string c;
  put(c, chunk_start_);
  put(c, chunk_end_);
  put(c, static_cast<std::uint64_t>(chunk_.size()));
  put(c, static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(chunk_.data()),
                                          static_cast<uInt>(chunk_.size()))));
  put_string(c, compression);
  put(c, static_cast<std::uint64_t>(compressed.size()));
  c += compressed;
  ChunkInfo info{};
  info.start_time = chunk_start_;
  info.end_time = chunk_end_;
  info.offset = write_record(kChunk, c);
  info.length = offset_ - info.offset;
  info.compressed = compressed.size();
  info.uncompressed = chunk_.size();
  const std::uint64_t index_start = offset_;
  for (std::size_t i = 0; i < channels_.size(); ++i) {
    auto& entries = chunk_index_[i];
    if (entries.empty()) continue;
    std::string m;
    put(m, channels_[i].id);
    put(m, static_cast<std::uint32_t>(entries.size() * 16));
    for (const auto& e : entries) {
      put(m, e.log_time);
      put(m, e.offset);
    }
    info.index_offsets.emplace_back(channels_[i].id, write_record(kMessageIndex, m));
    entries.clear();
  }
  info.index_length = offset_ - index_start;
  chunks_.push_back(std::move(info));
  chunk_compression_.push_back(compression);
  chunk_.clear();
  std::fflush(file_);
}

Expected<void> McapWriter::close(const std::vector<Attachment>& attachments) {
  if (closed_) return {};
  cut_chunk();
  closed_ = true;
  for (const auto& a : attachments) write_attachment(a);
  std::string data_end;
  put(data_end, std::uint32_t{0});  // the data section's CRC: not computed
  write_record(kDataEnd, data_end);

  // The summary: a group of records per opcode, each group's place in a summary offset.
  const std::uint64_t summary_start = offset_;
  std::vector<std::tuple<std::uint8_t, std::uint64_t, std::uint64_t>> groups;
  const auto group = [&](std::uint8_t op, const auto& write_all) {
    const std::uint64_t start = offset_;
    write_all();
    if (offset_ > start) groups.emplace_back(op, start, offset_ - start);
  };
  group(kSchema, [&] {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const std::string s = schema_record(i);
      std::fwrite(s.data(), 1, s.size(), file_);
      offset_ += s.size();
    }
  });
  group(kChannel, [&] {
    for (std::size_t i = 0; i < channels_.size(); ++i) {
      const std::string c = channel_record(i);
      std::fwrite(c.data(), 1, c.size(), file_);
      offset_ += c.size();
    }
  });
  group(kStatistics, [&] {
    std::string s;
    put(s, messages_);
    put(s, static_cast<std::uint16_t>(channels_.size()));
    put(s, static_cast<std::uint32_t>(channels_.size()));
    put(s, static_cast<std::uint32_t>(attachments_.size()));
    put(s, std::uint32_t{1});
    put(s, static_cast<std::uint32_t>(chunks_.size()));
    put(s, messages_ > 0 ? first_time_ : 0);
    put(s, messages_ > 0 ? last_time_ : 0);
    std::string counts;
    for (const auto& c : channels_) {
      put(counts, c.id);
      put(counts, c.count);
    }
    put_string(s, counts);
    write_record(kStatistics, s);
  });
  group(kChunkIndex, [&] {
    for (std::size_t k = 0; k < chunks_.size(); ++k) {
      const ChunkInfo& ci = chunks_[k];
      std::string s;
      put(s, ci.start_time);
      put(s, ci.end_time);
      put(s, ci.offset);
      put(s, ci.length);
      std::string offsets;
      for (const auto& [id, at] : ci.index_offsets) {
        put(offsets, id);
        put(offsets, at);
      }
      put_string(s, offsets);
      put(s, ci.index_length);
      put_string(s, chunk_compression_[k]);
      put(s, ci.compressed);
      put(s, ci.uncompressed);
      write_record(kChunkIndex, s);
    }
  });
  group(kAttachmentIndex, [&] {
    for (const auto& a : attachments_) {
      std::string s;
      put(s, a.offset);
      put(s, a.length);
      put(s, a.log_time);
      put(s, std::uint64_t{0});
      put(s, a.size);
      put_string(s, a.name);
      put_string(s, a.media_type);
      write_record(kAttachmentIndex, s);
    }
  });
  group(kMetadataIndex, [&] {
    std::string s;
    put(s, metadata_offset_);
    put(s, metadata_length_);
    put_string(s, "ehs_hil.columns");
    write_record(kMetadataIndex, s);
  });
  const std::uint64_t summary_offset_start = offset_;
  for (const auto& [op, start, length] : groups) {
    std::string s;
    put(s, op);
    put(s, start);
    put(s, length);
    write_record(kSummaryOffset, s);
  }
  std::string footer;
  put(footer, summary_start);
  put(footer, summary_offset_start);
  put(footer, std::uint32_t{0});  // the summary's CRC: not computed
  write_record(kFooter, footer);
  std::fwrite(kMagic, 1, kMagicSize, file_);
  const bool failed = std::ferror(file_) != 0;
  const bool closed = std::fclose(file_) == 0;
  if (failed || !closed)
    return fail("cannot write recording " + path_ + ": " + std::strerror(errno));
  return {};
}

}  // namespace hil::recording
