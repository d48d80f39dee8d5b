/// @file
/// ROS 1 bag reading after the published format description (http://wiki.ros.org/Bags/Format/2.0):
/// a record is a uint32 header length, the header (fields of a uint32 length and "name=value"), a
/// uint32 data length and the data; all integers little endian. bz2 chunks are decompressed with
/// libbz2, lz4 chunks (roslz4 writes the LZ4 frame format) with liblz4's frame API.

#include "heft/io/rosbag1_reader.hpp"
#include "bag_file.hpp"
#include "file_access.hpp"

#include <bzlib.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <utility>

namespace heft {

namespace {

enum Op : std::uint8_t {
  kOpMessageData = 0x02,
  kOpBagHeader = 0x03,
  kOpIndexData = 0x04,
  kOpChunk = 0x05,
  kOpChunkInfo = 0x06,
  kOpConnection = 0x07,
};

const char* OpName(int op) {
  switch (op) {
    case kOpMessageData: return "message data";
    case kOpBagHeader: return "bag header";
    case kOpIndexData: return "index data";
    case kOpChunk: return "chunk";
    case kOpChunkInfo: return "chunk info";
    case kOpConnection: return "connection";
    default: return "record";
  }
}

/// A record's header fields, name → value bytes.
using Fields = std::map<std::string, std::string, std::less<>>;

}  // namespace

struct Rosbag1Reader::Impl {
  std::string path;
  McapLimits limits;
  int fd = -1;
  std::uint64_t size = 0;
  std::uint64_t data_start = 0, index_pos = 0, pos = 0;
  std::vector<McapChannel> channels;
  std::vector<int> channel_index = std::vector<int>(65536, -1);
  std::vector<char> selected = std::vector<char>(65536, 1);
  std::vector<unsigned char> buf, compressed, chunk;
  std::uint64_t chunk_size = 0, chunk_pos = 0, chunk_offset = 0;
  bool in_chunk = false;

  ~Impl() {
    if (fd >= 0) ::close(fd);
  }

  [[noreturn]] void Fail(std::uint64_t offset, int op, std::uint64_t in_chunk_at, const std::string& field,
                         const std::string& problem) const {
    std::string where = detail::BagPlace(path, "chunk", in_chunk_at, offset, OpName(op));
    if (!field.empty()) where += ": field '" + field + "'";
    throw McapError(path, offset, OpName(op), field, where + ": " + problem);
  }

  void ReadAt(std::uint64_t offset, void* out, std::size_t n) const {
    int error = 0;
    const std::size_t done = detail::ReadAtOffset(fd, offset, out, n, error);
    if (error != 0) Fail(offset, 0, 0, "", std::string("cannot read: ") + std::strerror(error));
    if (done < n) Fail(offset, 0, 0, "", "the file ended early");
  }

  /// One record in `src` (file bytes read on demand when src is null) at `at` < `end`: parses the
  /// header's fields and returns the data's offset and length.
  struct Rec {
    int op = -1;
    Fields fields;
    std::uint64_t data_at = 0, data_len = 0, next = 0;
  };

  Rec Parse(const unsigned char* mem, std::uint64_t at, std::uint64_t end, std::uint64_t chunk_at) {
    Rec r;
    const auto get = [&](std::uint64_t off, std::size_t n, unsigned char* out) {
      if (n == 0) return;
      if (mem != nullptr) std::memcpy(out, mem + off, n);
      else ReadAt(off, out, n);
    };
    if (end - at < 4) Fail(at, -1, chunk_at, "header_len", std::to_string(end - at) + " byte(s) left, too few for a record");
    unsigned char b4[4];
    get(at, 4, b4);
    const std::uint64_t header_len = detail::LittleEndian(b4, 4);
    if (header_len > end - at - 4) {
      Fail(at, -1, chunk_at, "header_len",
           std::to_string(header_len) + " runs past the end (" + std::to_string(end - at - 4) + " bytes remain)");
    }
    if (header_len > limits.max_record_bytes) {
      Fail(at, -1, chunk_at, "header_len", "a record header of " + std::to_string(header_len) + " bytes");
    }
    std::vector<unsigned char> header(static_cast<std::size_t>(header_len));
    get(at + 4, header.size(), header.data());
    std::size_t i = 0;
    while (i < header.size()) {
      if (header.size() - i < 4) Fail(at, -1, chunk_at, "header", "a field length cut short");
      const std::uint64_t len = detail::LittleEndian(header.data() + i, 4);
      i += 4;
      if (len > header.size() - i) {
        Fail(at, -1, chunk_at, "header", "a field of " + std::to_string(len) + " bytes runs past the header");
      }
      const std::string_view f(reinterpret_cast<const char*>(header.data() + i), static_cast<std::size_t>(len));
      i += static_cast<std::size_t>(len);
      const std::size_t eq = f.find('=');
      if (eq == std::string_view::npos) Fail(at, -1, chunk_at, "header", "a field without '='");
      r.fields.emplace(std::string(f.substr(0, eq)), std::string(f.substr(eq + 1)));
    }
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1) Fail(at, -1, chunk_at, "op", "missing or not one byte");
    r.op = static_cast<unsigned char>(op->second[0]);
    const std::uint64_t data_len_at = at + 4 + header_len;
    if (end - data_len_at < 4) Fail(at, r.op, chunk_at, "data_len", "cut short");
    get(data_len_at, 4, b4);
    r.data_len = detail::LittleEndian(b4, 4);
    r.data_at = data_len_at + 4;
    if (r.data_len > end - r.data_at) {
      Fail(at, r.op, chunk_at, "data_len",
           std::to_string(r.data_len) + " runs past the end (" + std::to_string(end - r.data_at) + " bytes remain)");
    }
    r.next = r.data_at + r.data_len;
    return r;
  }

  std::uint64_t Field(const Rec& r, std::uint64_t at, std::uint64_t chunk_at, const char* name, std::size_t bytes) const {
    const auto it = r.fields.find(name);
    if (it == r.fields.end() || it->second.size() != bytes) {
      Fail(at, r.op, chunk_at, name, it == r.fields.end() ? "missing" : "not " + std::to_string(bytes) + " bytes");
    }
    return detail::LittleEndian(reinterpret_cast<const unsigned char*>(it->second.data()), bytes);
  }

  void AddConnection(const Rec& r, std::uint64_t at, std::uint64_t chunk_at, const unsigned char* data) {
    const std::uint64_t conn = Field(r, at, chunk_at, "conn", 4);
    if (conn > 65535) Fail(at, r.op, chunk_at, "conn", "connection " + std::to_string(conn) + ": heft reads up to 65536");
    const auto topic = r.fields.find("topic");
    if (topic == r.fields.end()) Fail(at, r.op, chunk_at, "topic", "missing");
    McapChannel c;
    c.id = static_cast<std::uint16_t>(conn);
    c.topic = topic->second;
    c.message_encoding = "ros1";
    // The data: the connection header, fields as in a record header; "type" is the message type.
    std::size_t i = 0;
    while (i + 4 <= r.data_len) {
      const std::uint64_t len = detail::LittleEndian(data + i, 4);
      i += 4;
      if (len > r.data_len - i) Fail(at, r.op, chunk_at, "data", "a connection header field runs past the record");
      const std::string_view f(reinterpret_cast<const char*>(data + i), static_cast<std::size_t>(len));
      i += static_cast<std::size_t>(len);
      if (f.substr(0, 5) == "type=") c.schema_name = std::string(f.substr(5));
    }
    if (channel_index[c.id] >= 0) return;
    channel_index[c.id] = static_cast<int>(channels.size());
    channels.push_back(std::move(c));
  }

  std::vector<unsigned char>& Data(const Rec& r) {
    if (r.data_len > limits.max_record_bytes) {
      Fail(r.data_at, r.op, 0, "data_len", "a record of " + std::to_string(r.data_len) + " bytes");
    }
    buf.resize(static_cast<std::size_t>(r.data_len) + 1);
    ReadAt(r.data_at, buf.data(), static_cast<std::size_t>(r.data_len));
    return buf;
  }

  void LoadChunk(const Rec& r, std::uint64_t at) {
    const std::uint64_t declared = Field(r, at, 0, "size", 4);
    const auto comp = r.fields.find("compression");
    if (comp == r.fields.end()) Fail(at, r.op, 0, "compression", "missing");
    if (declared > limits.max_chunk_bytes || r.data_len > limits.max_chunk_bytes) {
      Fail(at, r.op, 0, "size",
           "a chunk of " + std::to_string(std::max(declared, r.data_len)) + " bytes, more than the " +
               std::to_string(limits.max_chunk_bytes) + " heft reads into memory");
    }
    chunk.resize(static_cast<std::size_t>(declared) + 1);
    std::uint64_t produced = 0;
    if (comp->second == "none") {
      if (r.data_len != declared) {
        Fail(at, r.op, 0, "size", "an uncompressed chunk of " + std::to_string(r.data_len) + " bytes declares " +
                                      std::to_string(declared));
      }
      ReadAt(r.data_at, chunk.data(), static_cast<std::size_t>(declared));
      produced = declared;
    } else {
      compressed.resize(static_cast<std::size_t>(r.data_len) + 1);
      ReadAt(r.data_at, compressed.data(), static_cast<std::size_t>(r.data_len));
      if (comp->second == "bz2") {
        unsigned int out = static_cast<unsigned int>(declared);
        const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(chunk.data()), &out,
                                                  reinterpret_cast<char*>(compressed.data()),
                                                  static_cast<unsigned int>(r.data_len), 0, 0);
        if (rc == BZ_OUTBUFF_FULL) {
          Fail(at, r.op, 0, "size",
               "the bz2 data decompress to more than the " + std::to_string(declared) + " bytes the chunk declares");
        }
        if (rc != BZ_OK) Fail(at, r.op, 0, "data", "bz2: corrupted data (error " + std::to_string(rc) + ")");
        produced = out;
      } else if (comp->second == "lz4") {
        produced = Lz4(at, r, declared);
      } else {
        Fail(at, r.op, 0, "compression",
             "'" + PrintableText(comp->second) + "' is not a compression heft reads (none, bz2, lz4)");
      }
    }
    if (produced != declared) {
      Fail(at, r.op, 0, "size",
           "the " + comp->second + " data decompress to " + std::to_string(produced) + " bytes, the chunk declares " +
               std::to_string(declared));
    }
    chunk_size = declared;
    chunk_pos = 0;
    chunk_offset = at;
    in_chunk = true;
  }

  std::uint64_t Lz4(std::uint64_t at, const Rec& r, std::uint64_t declared) {
    const detail::Lz4Outcome z = detail::DecompressLz4Frames(compressed.data(), static_cast<std::size_t>(r.data_len),
                                                             chunk.data(), static_cast<std::size_t>(declared));
    if (!z.message.empty()) Fail(at, r.op, 0, z.too_large ? "size" : "data", z.message);
    return z.produced;
  }

  bool Message(const Rec& r, std::uint64_t at, std::uint64_t chunk_at, const unsigned char* data, McapMessage& m) {
    const std::uint64_t conn = Field(r, at, chunk_at, "conn", 4);
    const std::uint64_t time = Field(r, at, chunk_at, "time", 8);
    if (conn > 65535 || channel_index[conn] < 0) {
      Fail(at, r.op, chunk_at, "conn", "message on connection " + std::to_string(conn) + ", which no connection record defines");
    }
    if (selected[conn] == 0) return false;
    m.channel_id = static_cast<std::uint16_t>(conn);
    m.log_time = (time & 0xFFFFFFFFu) * 1000000000ull + (time >> 32);
    m.publish_time = m.log_time;
    m.data = std::string_view(reinterpret_cast<const char*>(data), static_cast<std::size_t>(r.data_len));
    m.record_offset = at;
    m.chunk_offset = chunk_at;
    return true;
  }

  bool Next(McapMessage& m) {
    while (true) {
      while (in_chunk && chunk_pos < chunk_size) {
        const std::uint64_t at = chunk_pos;
        const Rec r = Parse(chunk.data(), at, chunk_size, chunk_offset);
        chunk_pos = r.next;
        const unsigned char* data = chunk.data() + r.data_at;
        if (r.op == kOpConnection) AddConnection(r, at, chunk_offset, data);
        else if (r.op == kOpMessageData && Message(r, at, chunk_offset, data, m)) return true;
      }
      in_chunk = false;
      if (pos >= index_pos) return false;
      const std::uint64_t at = pos;
      const Rec r = Parse(nullptr, at, index_pos, 0);
      pos = r.next;
      if (r.op == kOpChunk) {
        LoadChunk(r, at);
      } else if (r.op == kOpConnection) {
        AddConnection(r, at, 0, Data(r).data());
      } else if (r.op == kOpMessageData) {
        if (Message(r, at, 0, Data(r).data(), m)) return true;
      }
    }
  }
};

Rosbag1Reader::Rosbag1Reader(const std::string& path, McapLimits limits) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.path = path;
  d.limits = limits;
  d.fd = detail::OpenBagFile(path, "", d.size);
  char magic[13] = {};
  if (d.size >= sizeof magic) d.ReadAt(0, magic, sizeof magic);
  if (d.size < sizeof magic || std::string_view(magic, sizeof magic) != kRosbag1Magic) {
    d.Fail(0, -1, 0, "", "not a ROS 1 bag of format 2.0 (it does not start with \"#ROSBAG V2.0\")");
  }
  const Impl::Rec h = d.Parse(nullptr, sizeof magic, d.size, 0);
  if (h.op != kOpBagHeader) d.Fail(sizeof magic, h.op, 0, "op", "the first record is not the bag header");
  d.index_pos = d.Field(h, sizeof magic, 0, "index_pos", 8);
  if (d.index_pos == 0) {
    d.Fail(sizeof magic, h.op, 0, "index_pos",
           "0: the bag was never closed (a recording that was killed); `rosbag reindex` repairs it");
  }
  if (d.index_pos < h.next || d.index_pos > d.size) {
    d.Fail(sizeof magic, h.op, 0, "index_pos", std::to_string(d.index_pos) + " is outside the file's records");
  }
  d.data_start = d.pos = h.next;
  // The index section: connection records (and chunk infos).
  std::uint64_t at = d.index_pos;
  while (at < d.size) {
    const Impl::Rec r = d.Parse(nullptr, at, d.size, 0);
    if (r.op == kOpConnection) d.AddConnection(r, at, 0, d.Data(r).data());
    at = r.next;
  }
}

Rosbag1Reader::~Rosbag1Reader() = default;

const std::vector<McapChannel>& Rosbag1Reader::Channels() const noexcept { return impl_->channels; }

void Rosbag1Reader::SelectChannels(std::set<std::uint16_t> ids) {
  std::fill(impl_->selected.begin(), impl_->selected.end(), ids.empty() ? 1 : 0);
  for (std::uint16_t id : ids) impl_->selected[id] = 1;
}

bool Rosbag1Reader::Next(McapMessage& message) { return impl_->Next(message); }

std::string Rosbag1Reader::Where(const McapMessage& m) const {
  return detail::BagPlace(impl_->path, "chunk", m.chunk_offset, m.record_offset, "message data");
}

const std::string& Rosbag1Reader::path() const noexcept { return impl_->path; }

bool HasRosbag1Magic(const std::string& path) { return detail::RegularFileStartsWith(path, kRosbag1Magic); }
bool HasAnyRosbagMagic(const std::string& path) { return detail::RegularFileStartsWith(path, "#ROSBAG V"); }

}  // namespace heft
