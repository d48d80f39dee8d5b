/// @file
/// MCAP reading after the public specification (https://mcap.dev/spec): records are an opcode byte,
/// a little-endian uint64 length and the content; strings and byte arrays carry uint32 length
/// prefixes, a chunk's records a uint64 one; a file is magic, header, data section, data end,
/// optional summary and summary offsets, footer, magic. zstd chunks are decompressed with libzstd,
/// lz4 chunks (the LZ4 frame format) with liblz4's frame API.

#include "heft/io/mcap_reader.hpp"
#include "file_magic.hpp"

#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zstd.h>
#include <zstd_errors.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <utility>

namespace heft {

McapError::McapError(const std::string& file, std::uint64_t offset, std::string record, const std::string& field,
                     const std::string& what)
    : LogFormatError(file, 0, 0, field, what), offset_(offset), record_(std::move(record)) {}

namespace {

enum Opcode : std::uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

const char* OpcodeName(std::uint8_t op) {
  switch (op) {
    case kHeader: return "Header";
    case kFooter: return "Footer";
    case kSchema: return "Schema";
    case kChannel: return "Channel";
    case kMessage: return "Message";
    case kChunk: return "Chunk";
    case kMessageIndex: return "Message Index";
    case kChunkIndex: return "Chunk Index";
    case kAttachment: return "Attachment";
    case kAttachmentIndex: return "Attachment Index";
    case kStatistics: return "Statistics";
    case kMetadata: return "Metadata";
    case kMetadataIndex: return "Metadata Index";
    case kSummaryOffset: return "Summary Offset";
    case kDataEnd: return "Data End";
    default: return "unknown record";
  }
}

constexpr std::uint64_t kRecordPrefix = 9;     // opcode + uint64 length
constexpr std::uint64_t kFooterContent = 20;   // summary_start, summary_offset_start, summary_crc
constexpr std::uint64_t kFooterRecord = kRecordPrefix + kFooterContent;

std::uint64_t Le(const unsigned char* p, int bytes) {
  std::uint64_t v = 0;
  for (int i = bytes - 1; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

std::string Hex(std::string_view bytes) {
  std::string out;
  char b[4];
  for (unsigned char c : bytes) {
    std::snprintf(b, sizeof b, "%s%02X", out.empty() ? "" : " ", c);
    out += b;
  }
  return out;
}

/// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320), the checksum MCAP uses.
std::uint32_t Crc32(const unsigned char* data, std::size_t n) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) != 0 ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) c = table[(c ^ data[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

}  // namespace

struct McapReader::Impl {
  std::string path;
  McapLimits limits;
  int fd = -1;
  std::uint64_t size = 0;
  std::string profile;
  std::uint64_t data_start = 0;  // first record after the header
  std::uint64_t data_end = 0;    // end of the data section: the summary's start, or the footer's
  std::uint64_t pos = 0;         // next top-level record
  bool finished = false;

  std::vector<McapChannel> channels;
  std::vector<int> channel_index = std::vector<int>(65536, -1);  // id → channels[], −1: unknown
  std::vector<McapSchema> schemas;
  std::vector<int> schema_index = std::vector<int>(65536, -1);
  bool channels_complete = false;  // channels holds every channel of the file
  std::vector<char> selected = std::vector<char>(65536, 1);

  std::vector<unsigned char> record;      // a top-level record's content
  std::vector<unsigned char> compressed;  // a compressed chunk's records
  std::vector<unsigned char> chunk;       // the current chunk's records, uncompressed
  std::uint64_t chunk_size = 0, chunk_pos = 0, chunk_offset = 0;
  std::uint64_t chunk_records_offset = 0;  // file offset of the chunk's records field (uncompressed chunks)
  bool in_chunk = false;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  // -- errors ---------------------------------------------------------------------------------

  [[noreturn]] void Fail(std::uint64_t offset, const std::string& record_name, std::uint64_t in_chunk_at,
                         const std::string& field, const std::string& problem) const {
    std::string where = in_chunk_at > 0 ? path + ": Chunk at byte " + std::to_string(in_chunk_at) +
                                              ", byte " + std::to_string(offset) + " of its records (" + record_name + ")"
                                        : path + ": byte " + std::to_string(offset) + " (" + record_name + ")";
    if (!field.empty()) where += ": field '" + field + "'";
    throw McapError(path, offset, record_name, field, where + ": " + problem);
  }

  /// Reads exactly n bytes at `offset`. @throws McapError on a read error or a short read.
  void ReadAt(std::uint64_t offset, void* out, std::size_t n, const char* record_name) const {
    std::size_t done = 0;
    auto* p = static_cast<unsigned char*>(out);
    while (done < n) {
      const ssize_t r = ::pread(fd, p + done, n - done, static_cast<off_t>(offset + done));
      if (r < 0 && errno == EINTR) continue;
      if (r < 0) Fail(offset, record_name, 0, "", std::string("cannot read: ") + std::strerror(errno));
      if (r == 0) {
        Fail(offset, record_name, 0, "",
             "the file ends after " + std::to_string(offset + done) + " bytes, inside the record (it shrank while read?)");
      }
      done += static_cast<std::size_t>(r);
    }
  }

  // -- a bounded cursor over one record's content -----------------------------------------------

  struct Cursor {
    const Impl* impl;
    const unsigned char* p;
    std::uint64_t n;
    std::uint64_t i = 0;
    std::uint64_t offset;      // of the record, for messages
    const char* record_name;
    std::uint64_t chunk_at;    // of the enclosing chunk, 0: none

    const unsigned char* Take(std::uint64_t bytes, const char* field) {
      if (bytes > n - i) {
        impl->Fail(offset, record_name, chunk_at, field,
                   "needs " + std::to_string(bytes) + " byte(s) at byte " + std::to_string(i) + " of the record, " +
                       std::to_string(n - i) + " remain (record length " + std::to_string(n) + ")");
      }
      const unsigned char* at = p + i;
      i += bytes;
      return at;
    }
    std::uint16_t U16(const char* field) { return static_cast<std::uint16_t>(Le(Take(2, field), 2)); }
    std::uint32_t U32(const char* field) { return static_cast<std::uint32_t>(Le(Take(4, field), 4)); }
    std::uint64_t U64(const char* field) { return Le(Take(8, field), 8); }
    std::string_view Bytes32(const char* field) {
      const std::uint64_t len = U32(field);
      return {reinterpret_cast<const char*>(Take(len, field)), static_cast<std::size_t>(len)};
    }
    std::string Str(const char* field) { return std::string(Bytes32(field)); }
  };

  Cursor At(const std::vector<unsigned char>& buf, std::uint64_t n, std::uint64_t offset, std::uint8_t op,
            std::uint64_t chunk_at) const {
    return Cursor{this, buf.data(), n, 0, offset, OpcodeName(op), chunk_at};
  }

  // -- records -------------------------------------------------------------------------------

  void AddSchema(Cursor c) {
    McapSchema s;
    s.id = c.U16("id");
    s.name = c.Str("name");
    s.encoding = c.Str("encoding");
    (void)c.Bytes32("data");
    if (s.id == 0) c.impl->Fail(c.offset, c.record_name, c.chunk_at, "id", "schema id 0 is reserved (no schema)");
    const int known = schema_index[s.id];
    if (known >= 0) {
      if (schemas[known].name != s.name) {
        Fail(c.offset, c.record_name, c.chunk_at, "id",
             "schema " + std::to_string(s.id) + " is defined twice, as '" + schemas[known].name + "' and '" + s.name + "'");
      }
      return;
    }
    schema_index[s.id] = static_cast<int>(schemas.size());
    schemas.push_back(std::move(s));
  }

  void AddChannel(Cursor c) {
    McapChannel ch;
    ch.id = c.U16("id");
    ch.schema_id = c.U16("schema_id");
    ch.topic = c.Str("topic");
    ch.message_encoding = c.Str("message_encoding");
    // metadata: a map with a uint32 byte length; not needed
    const std::uint64_t meta = c.U32("metadata");
    (void)c.Take(meta, "metadata");
    if (ch.schema_id != 0) {
      const int s = schema_index[ch.schema_id];
      if (s < 0) {
        Fail(c.offset, c.record_name, c.chunk_at, "schema_id",
             "channel " + std::to_string(ch.id) + " ('" + ch.topic + "') names schema " + std::to_string(ch.schema_id) +
                 ", which no Schema record before it defines");
      }
      ch.schema_name = schemas[s].name;
    }
    const int known = channel_index[ch.id];
    if (known >= 0) {
      if (channels[known].topic != ch.topic || channels[known].schema_name != ch.schema_name) {
        Fail(c.offset, c.record_name, c.chunk_at, "id",
             "channel " + std::to_string(ch.id) + " is defined twice, as '" + channels[known].topic + "' and '" +
                 ch.topic + "'");
      }
      return;
    }
    channel_index[ch.id] = static_cast<int>(channels.size());
    channels.push_back(std::move(ch));
  }

  /// Parses a Message record's fields; false if its channel is not selected (or `want` is false).
  bool ParseMessage(Cursor c, McapMessage& m, bool want) {
    m.channel_id = c.U16("channel_id");
    m.sequence = c.U32("sequence");
    m.log_time = c.U64("log_time");
    m.publish_time = c.U64("publish_time");
    if (channel_index[m.channel_id] < 0) {
      Fail(c.offset, c.record_name, c.chunk_at, "channel_id",
           "message on channel " + std::to_string(m.channel_id) + ", which no Channel record before it defines");
    }
    if (!want || selected[m.channel_id] == 0) return false;
    m.data = std::string_view(reinterpret_cast<const char*>(c.p + c.i), static_cast<std::size_t>(c.n - c.i));
    m.record_offset = c.offset;
    m.chunk_offset = c.chunk_at;
    return true;
  }

  /// Reads a top-level record's opcode and length at `at`, checked against `end`.
  std::pair<std::uint8_t, std::uint64_t> Prefix(std::uint64_t at, std::uint64_t end, const char* section) const {
    if (end - at < kRecordPrefix) {
      Fail(at, "record", 0, "",
           std::to_string(end - at) + " byte(s) left in the " + section + ", too few for a record's opcode and length");
    }
    unsigned char b[kRecordPrefix];
    ReadAt(at, b, sizeof b, "record");
    const std::uint8_t op = b[0];
    const std::uint64_t len = Le(b + 1, 8);
    if (len > end - at - kRecordPrefix) {
      Fail(at, OpcodeName(op), 0, "length",
           "record length " + std::to_string(len) + " runs past the end of the " + section + " (" +
               std::to_string(end - at - kRecordPrefix) + " byte(s) remain)");
    }
    return {op, len};
  }

  /// Reads a top-level record's content into `record`, bounded by max_record_bytes.
  void Load(std::uint64_t at, std::uint8_t op, std::uint64_t len) {
    if (len > limits.max_record_bytes) {
      Fail(at, OpcodeName(op), 0, "length",
           "record of " + std::to_string(len) + " bytes, more than the " + std::to_string(limits.max_record_bytes) +
               " heft reads into memory");
    }
    record.resize(static_cast<std::size_t>(len));
    ReadAt(at + kRecordPrefix, record.data(), record.size(), OpcodeName(op));
  }

  /// Reads and decompresses the chunk record at `at` (content length `len`) into `chunk`.
  void LoadChunk(std::uint64_t at, std::uint64_t len) {
    const char* name = OpcodeName(kChunk);
    // message_start_time, message_end_time, uncompressed_size, uncompressed_crc, compression length
    constexpr std::uint64_t kFixed = 8 + 8 + 8 + 4 + 4;
    if (len < kFixed + 8) {
      Fail(at, name, 0, "length", "chunk record of " + std::to_string(len) + " bytes, shorter than its fixed fields");
    }
    unsigned char head[kFixed];
    ReadAt(at + kRecordPrefix, head, kFixed, name);
    const std::uint64_t uncompressed_size = Le(head + 16, 8);
    const std::uint32_t crc = static_cast<std::uint32_t>(Le(head + 24, 4));
    const std::uint64_t compression_len = Le(head + 28, 4);
    if (compression_len > len - kFixed - 8) {
      Fail(at, name, 0, "compression",
           "string of " + std::to_string(compression_len) + " bytes runs past the record (" +
               std::to_string(len - kFixed - 8) + " remain)");
    }
    if (compression_len > 64) {
      Fail(at, name, 0, "compression", "a compression name of " + std::to_string(compression_len) + " bytes");
    }
    std::string compression(static_cast<std::size_t>(compression_len), '\0');
    ReadAt(at + kRecordPrefix + kFixed, compression.data(), compression.size(), name);
    unsigned char rl[8];
    const std::uint64_t records_at = at + kRecordPrefix + kFixed + compression_len + 8;
    ReadAt(records_at - 8, rl, 8, name);
    const std::uint64_t records_len = Le(rl, 8);
    const std::uint64_t room = len - kFixed - compression_len - 8;
    if (records_len > room) {
      Fail(at, name, 0, "records",
           "length " + std::to_string(records_len) + " runs past the record (" + std::to_string(room) + " bytes remain)");
    }
    if (uncompressed_size > limits.max_chunk_bytes || records_len > limits.max_chunk_bytes) {
      Fail(at, name, 0, uncompressed_size > limits.max_chunk_bytes ? "uncompressed_size" : "records",
           "a chunk of " + std::to_string(std::max(uncompressed_size, records_len)) + " bytes, more than the " +
               std::to_string(limits.max_chunk_bytes) + " heft reads into memory");
    }
    chunk.resize(static_cast<std::size_t>(uncompressed_size) + 1);  // + 1: never a null data() for an empty chunk
    if (compression.empty()) {
      if (records_len != uncompressed_size) {
        Fail(at, name, 0, "uncompressed_size",
             "an uncompressed chunk of " + std::to_string(records_len) + " record bytes declares " +
                 std::to_string(uncompressed_size));
      }
      ReadAt(records_at, chunk.data(), static_cast<std::size_t>(records_len), name);
    } else {
      compressed.resize(static_cast<std::size_t>(records_len) + 1);
      ReadAt(records_at, compressed.data(), static_cast<std::size_t>(records_len), name);
      std::uint64_t produced = 0;
      if (compression == "zstd") {
        produced = Zstd(at, records_len, uncompressed_size);
      } else if (compression == "lz4") {
        produced = Lz4(at, records_len, uncompressed_size);
      } else {
        Fail(at, name, 0, "compression",
             "'" + PrintableText(compression) + "' is not a compression heft reads (it reads none, zstd and lz4)");
      }
      if (produced != uncompressed_size) {
        Fail(at, name, 0, "uncompressed_size",
             "the " + compression + " data decompress to " + std::to_string(produced) + " bytes, the chunk declares " +
                 std::to_string(uncompressed_size));
      }
    }
    if (crc != 0) {
      const std::uint32_t got = Crc32(chunk.data(), static_cast<std::size_t>(uncompressed_size));
      if (got != crc) {
        char b[96];
        std::snprintf(b, sizeof b, "the records' CRC-32 is %08X, the chunk declares %08X (corrupted)", got, crc);
        Fail(at, name, 0, "uncompressed_crc", b);
      }
    }
    chunk_size = uncompressed_size;
    chunk_pos = 0;
    chunk_offset = at;
    chunk_records_offset = records_at;
    in_chunk = true;
  }

  std::uint64_t Zstd(std::uint64_t at, std::uint64_t n, std::uint64_t declared) {
    const std::size_t r = ZSTD_decompress(chunk.data(), static_cast<std::size_t>(declared), compressed.data(),
                                          static_cast<std::size_t>(n));
    if (ZSTD_isError(r) != 0) {
      const bool too_big = ZSTD_getErrorCode(r) == ZSTD_error_dstSize_tooSmall;
      Fail(at, "Chunk", 0, too_big ? "uncompressed_size" : "records",
           too_big ? "the zstd data decompress to more than the " + std::to_string(declared) + " bytes the chunk declares"
                   : std::string("zstd: ") + ZSTD_getErrorName(r));
    }
    return r;
  }

  std::uint64_t Lz4(std::uint64_t at, std::uint64_t n, std::uint64_t declared) {
    LZ4F_dctx* ctx = nullptr;
    if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)) != 0) {
      Fail(at, "Chunk", 0, "records", "lz4: cannot create a decompression context");
    }
    struct Free {
      LZ4F_dctx* c;
      ~Free() { LZ4F_freeDecompressionContext(c); }
    } free_ctx{ctx};
    const unsigned char* src = compressed.data();
    std::size_t src_left = static_cast<std::size_t>(n);
    std::size_t used = 0;
    const std::size_t cap = static_cast<std::size_t>(declared);
    while (src_left > 0 || used < cap) {
      std::size_t dst_size = cap - used, src_size = src_left;
      const std::size_t r = LZ4F_decompress(ctx, chunk.data() + used, &dst_size, src, &src_size, nullptr);
      if (LZ4F_isError(r) != 0) Fail(at, "Chunk", 0, "records", std::string("lz4: ") + LZ4F_getErrorName(r));
      used += dst_size;
      src += src_size;
      src_left -= src_size;
      if (r == 0 && src_left == 0) break;  // the last frame is complete
      if (dst_size == 0 && src_size == 0) {
        if (used == cap && r != 0) {
          Fail(at, "Chunk", 0, "uncompressed_size",
               "the lz4 data decompress to more than the " + std::to_string(declared) + " bytes the chunk declares");
        }
        Fail(at, "Chunk", 0, "records", "lz4: the frame is cut short (" + std::to_string(used) + " bytes decompressed)");
      }
    }
    return used;
  }

  /// The next record inside the current chunk. Returns true with `m` filled for a selected message.
  bool NextInChunk(McapMessage& m, bool want) {
    while (chunk_pos < chunk_size) {
      const std::uint64_t rec_at = chunk_pos;
      // For messages: an uncompressed chunk's records are at known file offsets; a compressed
      // chunk's are named by their offset in the uncompressed records.
      const std::uint64_t named = chunk_pos;
      if (chunk_size - chunk_pos < kRecordPrefix) {
        Fail(named, "record", chunk_offset, "",
             std::to_string(chunk_size - chunk_pos) + " byte(s) left in the chunk, too few for a record");
      }
      const std::uint8_t op = chunk[chunk_pos];
      const std::uint64_t len = Le(chunk.data() + chunk_pos + 1, 8);
      if (len > chunk_size - chunk_pos - kRecordPrefix) {
        Fail(named, OpcodeName(op), chunk_offset, "length",
             "record length " + std::to_string(len) + " runs past the end of the chunk (" +
                 std::to_string(chunk_size - chunk_pos - kRecordPrefix) + " byte(s) remain)");
      }
      chunk_pos += kRecordPrefix + len;
      Cursor c{this, chunk.data() + rec_at + kRecordPrefix, len, 0, named, OpcodeName(op), chunk_offset};
      switch (op) {
        case kSchema: AddSchema(c); break;
        case kChannel: AddChannel(c); break;
        case kMessage:
          if (ParseMessage(c, m, want)) return true;
          break;
        default: break;  // other records do not belong in a chunk; unknown ones are skipped (spec)
      }
    }
    in_chunk = false;
    return false;
  }

  /// The next selected message of the data section, or false at its end. `want` false: read only
  /// for the schemas and channels.
  bool NextMessage(McapMessage& m, bool want) {
    while (true) {
      if (in_chunk && NextInChunk(m, want)) return true;
      if (finished || pos >= data_end) {
        finished = true;
        return false;
      }
      const std::uint64_t at = pos;
      const auto [op, len] = Prefix(at, data_end, "data section");
      pos = at + kRecordPrefix + len;
      switch (op) {
        case kSchema:
          Load(at, op, len);
          AddSchema(At(record, len, at, op, 0));
          break;
        case kChannel:
          Load(at, op, len);
          AddChannel(At(record, len, at, op, 0));
          break;
        case kMessage:
          Load(at, op, len);
          if (ParseMessage(At(record, len, at, op, 0), m, want)) return true;
          break;
        case kChunk: LoadChunk(at, len); break;
        case kDataEnd: finished = true; return false;
        case kHeader:
        case kFooter:
          Fail(at, OpcodeName(op), 0, "opcode", std::string("a ") + OpcodeName(op) + " record inside the data section");
        default: break;  // indexes, attachments, metadata, statistics, unknown records: skipped unread
      }
    }
  }

  void ReadSummary(std::uint64_t start, std::uint64_t end) {
    std::uint64_t at = start;
    while (at < end) {
      const auto [op, len] = Prefix(at, end, "summary section");
      if (op == kSchema || op == kChannel) {
        Load(at, op, len);
        if (op == kSchema) AddSchema(At(record, len, at, op, 0));
        else AddChannel(At(record, len, at, op, 0));
      }
      at += kRecordPrefix + len;
    }
  }
};

bool HasMcapMagic(const std::string& path) { return detail::RegularFileStartsWith(path, kMcapMagic); }

McapReader::McapReader(const std::string& path, McapLimits limits) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = path;
  d.limits = limits;
  d.fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (d.fd < 0) throw McapError(path, 0, "", "", path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(d.fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    throw McapError(path, 0, "", "", path + ": not a regular file (an MCAP bag is read from a file)");
  }
  d.size = static_cast<std::uint64_t>(st.st_size);
  char magic[8] = {};
  const std::size_t head = static_cast<std::size_t>(std::min<std::uint64_t>(d.size, 8));
  d.ReadAt(0, magic, head, "magic");
  if (std::string_view(magic, head) != kMcapMagic) {
    d.Fail(0, "magic", 0, "",
           "not an MCAP file: it starts with " + Hex(std::string_view(magic, head)) + ", MCAP with " + Hex(kMcapMagic));
  }
  // The header record.
  const auto [op, len] = d.Prefix(8, d.size, "file");
  if (op != kHeader) {
    d.Fail(8, OpcodeName(op), 0, "opcode", "the first record is not a Header (opcode 0x01)");
  }
  d.Load(8, op, len);
  Impl::Cursor c = d.At(d.record, len, 8, op, 0);
  d.profile = c.Str("profile");
  (void)c.Str("library");
  d.data_start = 8 + kRecordPrefix + len;
  // The footer and the closing magic.
  const std::uint64_t min_end = d.data_start + kFooterRecord + 8;
  char tail[8] = {};
  if (d.size >= min_end) d.ReadAt(d.size - 8, tail, 8, "magic");
  unsigned char footer[kFooterRecord] = {};
  if (d.size >= min_end) d.ReadAt(d.size - 8 - kFooterRecord, footer, kFooterRecord, "Footer");
  if (d.size < min_end || std::string_view(tail, 8) != kMcapMagic || footer[0] != kFooter ||
      Le(footer + 1, 8) != kFooterContent) {
    d.Fail(d.size, "Footer", 0, "",
           "the file does not end in MCAP's footer and magic: it is cut short (a recording that was killed, an "
           "interrupted copy); `mcap recover` writes a complete copy");
  }
  const std::uint64_t footer_at = d.size - 8 - kFooterRecord;
  const std::uint64_t summary_start = Le(footer + 9, 8);
  const std::uint64_t summary_offset_start = Le(footer + 17, 8);
  if (summary_start != 0 && (summary_start < d.data_start || summary_start > footer_at)) {
    d.Fail(footer_at, "Footer", 0, "summary_start",
           std::to_string(summary_start) + " is outside the file's records (" + std::to_string(d.data_start) + " … " +
               std::to_string(footer_at) + ")");
  }
  if (summary_offset_start != 0 && (summary_offset_start < summary_start || summary_offset_start > footer_at)) {
    d.Fail(footer_at, "Footer", 0, "summary_offset_start",
           std::to_string(summary_offset_start) + " is outside the summary section");
  }
  d.data_end = summary_start != 0 ? summary_start : footer_at;
  d.pos = d.data_start;
  if (summary_start != 0) {
    d.ReadSummary(summary_start, summary_offset_start != 0 ? summary_offset_start : footer_at);
    d.channels_complete = !d.channels.empty();
  }
}

McapReader::~McapReader() = default;

const std::vector<McapChannel>& McapReader::Channels() {
  Impl& d = *impl_;
  if (!d.channels_complete) {
    // No summary: one pass over the data section for its channels, then back to its start.
    d.pos = d.data_start;
    d.in_chunk = false;
    d.finished = false;
    McapMessage m;
    while (d.NextMessage(m, false)) {
    }
    d.channels_complete = true;
    d.pos = d.data_start;
    d.in_chunk = false;
    d.finished = false;
  }
  return d.channels;
}

void McapReader::SelectChannels(std::set<std::uint16_t> channel_ids) {
  std::fill(impl_->selected.begin(), impl_->selected.end(), channel_ids.empty() ? 1 : 0);
  for (std::uint16_t id : channel_ids) impl_->selected[id] = 1;
}

bool McapReader::Next(McapMessage& message) { return impl_->NextMessage(message, true); }

std::string McapReader::Where(const McapMessage& m) const {
  if (m.chunk_offset > 0) {
    return impl_->path + ": Chunk at byte " + std::to_string(m.chunk_offset) + ", byte " +
           std::to_string(m.record_offset) + " of its records (Message)";
  }
  return impl_->path + ": byte " + std::to_string(m.record_offset) + " (Message)";
}

const std::string& McapReader::path() const noexcept { return impl_->path; }
std::string_view McapReader::profile() const noexcept { return impl_->profile; }
std::uint64_t McapReader::file_bytes() const noexcept { return impl_->size; }

}  // namespace heft
