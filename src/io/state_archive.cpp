#include "heft/io/state_archive.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "heft/io/output_file.hpp"
#include "file_access.hpp"

namespace heft {

namespace {

constexpr char kMagic[8] = {'H', 'E', 'F', 'T', 'C', 'K', 'P', 'T'};
constexpr std::size_t kMaxTagLength = 255;
// magic, version, fingerprint length, payload length, CRC.
constexpr std::size_t kFixedBytes = 8 + 4 + 4 + 8 + 4;

std::array<std::uint32_t, 256> MakeCrcTable() noexcept {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1U) != 0 ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

template <class T>
T Get(std::span<const std::uint8_t> bytes, std::size_t offset) noexcept {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof(T));
  return value;
}

[[noreturn]] void Refuse(CheckpointFailure failure, const std::string& name, const std::string& reason) {
  throw CheckpointError(failure, "checkpoint " + name + ": " + reason);
}

std::string SystemReason(int err) { return std::strerror(err); }

}  // namespace

// ---------------------------------------------------------------------------------------------
// Archives.

void StateWriter::Tag(std::string_view name) {
  if (name.empty() || name.size() > kMaxTagLength) {
    throw std::invalid_argument("StateWriter::Tag: a section name must have 1 to 255 bytes, got " +
                                std::to_string(name.size()));
  }
  const auto n = static_cast<std::uint8_t>(name.size());
  Bytes(&n, 1);
  Bytes(name.data(), name.size());
}

void StateWriter::Fail(const std::string& what) const {
  throw CheckpointError(CheckpointFailure::kState, "state writer: " + what);
}

StateReader::StateReader(std::span<const std::uint8_t> bytes, std::string context)
    : bytes_(bytes), context_(std::move(context)) {}

void StateReader::Fail(const std::string& what) const {
  std::string where = "at byte " + std::to_string(offset_);
  if (!last_tag_.empty()) where += " (in section '" + last_tag_ + "')";
  throw CheckpointError(CheckpointFailure::kState, context_ + ": state does not fit this object: " + where + ", found " + what);
}

void StateReader::Underflow(std::size_t size) const {
  Fail("the end of the data (" + std::to_string(remaining()) + " bytes left, " + std::to_string(size) + " needed)");
}

void StateReader::Tag(std::string_view name) {
  const std::size_t at = offset_;
  std::string found;
  if (remaining() >= 1) {
    const std::uint8_t n = bytes_[offset_];
    if (n >= 1 && n <= remaining() - 1) {
      found.assign(reinterpret_cast<const char*>(bytes_.data() + offset_ + 1), n);
    }
  }
  if (found != name) {
    std::string printable;
    for (const char c : found) printable += (c >= 32 && c < 127) ? c : '?';
    throw CheckpointError(CheckpointFailure::kState,
                          context_ + ": state does not fit this object: at byte " + std::to_string(at) +
                              " expected section '" + std::string(name) + "', found " +
                              (found.empty() ? std::string("no section marker") : "section '" + printable + "'") +
                              (last_tag_.empty() ? std::string() : " (after section '" + last_tag_ + "')"));
  }
  offset_ += 1 + found.size();
  last_tag_ = found;
}

void StateReader::ExpectEnd() const {
  if (remaining() != 0) Fail(std::to_string(remaining()) + " bytes after the last value");
}

// ---------------------------------------------------------------------------------------------
// Checkpoint files.

std::uint32_t Crc32(std::span<const std::uint8_t> bytes) noexcept {
  static const std::array<std::uint32_t, 256> table = MakeCrcTable();
  std::uint32_t c = 0xFFFFFFFFU;
  for (const std::uint8_t b : bytes) c = table[(c ^ b) & 0xFFU] ^ (c >> 8);
  return c ^ 0xFFFFFFFFU;
}

std::vector<std::uint8_t> EncodeCheckpoint(std::string_view fingerprint, std::span<const std::uint8_t> payload) {
  if (fingerprint.size() > 0xFFFFFFFFU) throw std::invalid_argument("checkpoint fingerprint longer than 4 GiB");
  std::vector<std::uint8_t> out(kFixedBytes + fingerprint.size() + payload.size());
  std::uint8_t* p = out.data();
  const auto put = [&p](const void* data, std::size_t size) {
    if (size > 0) std::memcpy(p, data, size);  // little-endian host (static_assert in the header)
    p += size;
  };
  const std::uint32_t version = kCheckpointFormatVersion;
  const auto fp_length = static_cast<std::uint32_t>(fingerprint.size());
  const std::uint64_t payload_length = payload.size();
  put(kMagic, 8);
  put(&version, 4);
  put(&fp_length, 4);
  put(fingerprint.data(), fingerprint.size());
  put(&payload_length, 8);
  put(payload.data(), payload.size());
  const std::uint32_t crc = Crc32(std::span<const std::uint8_t>(out.data(), out.size() - 4));
  put(&crc, 4);
  return out;
}

std::vector<std::uint8_t> DecodeCheckpoint(std::span<const std::uint8_t> file, std::string_view expected_fingerprint,
                                           const std::string& name) {
  const std::size_t size = file.size();
  if (size < 8 || std::memcmp(file.data(), kMagic, 8) != 0) {
    if (size < 8 && (size == 0 || std::memcmp(file.data(), kMagic, size) == 0)) {
      Refuse(CheckpointFailure::kTruncated, name, "truncated: " + std::to_string(size) + " bytes, not even the magic");
    }
    Refuse(CheckpointFailure::kNotACheckpoint, name, "not a heft checkpoint (no HEFTCKPT magic)");
  }
  if (size < 12) Refuse(CheckpointFailure::kTruncated, name, "truncated: " + std::to_string(size) + " bytes, no version");
  const auto version = Get<std::uint32_t>(file, 8);
  if (version != kCheckpointFormatVersion) {
    Refuse(CheckpointFailure::kVersion, name,
           "format version " + std::to_string(version) + ", this build reads version " +
               std::to_string(kCheckpointFormatVersion));
  }
  if (size < kFixedBytes) {
    Refuse(CheckpointFailure::kTruncated, name,
           "truncated: " + std::to_string(size) + " bytes, shorter than any checkpoint (" + std::to_string(kFixedBytes) +
               ")");
  }
  const std::uint64_t fp_length = Get<std::uint32_t>(file, 12);
  if (fp_length > size - kFixedBytes) {
    Refuse(CheckpointFailure::kTruncated, name,
           "truncated: " + std::to_string(size) + " bytes, the header announces a fingerprint of " +
               std::to_string(fp_length));
  }
  const std::size_t payload_at = 16 + static_cast<std::size_t>(fp_length) + 8;
  const std::uint64_t payload_length = Get<std::uint64_t>(file, payload_at - 8);
  const std::uint64_t expected_size = static_cast<std::uint64_t>(payload_at) + 4;
  if (payload_length > size - expected_size) {
    Refuse(CheckpointFailure::kTruncated, name,
           "truncated: " + std::to_string(size) + " bytes, the header announces " +
               std::to_string(expected_size + payload_length));
  }
  if (payload_length < size - expected_size) {
    Refuse(CheckpointFailure::kCorrupted, name,
           "corrupted: " + std::to_string(size) + " bytes, the header announces " +
               std::to_string(expected_size + payload_length));
  }
  const std::size_t crc_at = payload_at + static_cast<std::size_t>(payload_length);
  const std::uint32_t stored = Get<std::uint32_t>(file, crc_at);
  const std::uint32_t computed = Crc32(file.first(crc_at));
  if (stored != computed) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "corrupted: CRC-32 mismatch (stored %08x, computed %08x)", stored, computed);
    Refuse(CheckpointFailure::kCorrupted, name, buf);
  }
  const std::string_view fingerprint(reinterpret_cast<const char*>(file.data() + 16),
                                     static_cast<std::size_t>(fp_length));
  if (fingerprint != expected_fingerprint) {
    Refuse(CheckpointFailure::kFingerprint, name,
           "written with other options: fingerprint '" + std::string(fingerprint) + "', expected '" +
               std::string(expected_fingerprint) + "'");
  }
  return {file.begin() + static_cast<std::ptrdiff_t>(payload_at),
          file.begin() + static_cast<std::ptrdiff_t>(crc_at)};
}

void WriteCheckpointFile(const std::string& path, std::string_view fingerprint, std::span<const std::uint8_t> payload) {
  const std::vector<std::uint8_t> bytes = EncodeCheckpoint(fingerprint, payload);
  try {
    WriteOutputFile(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const OutputError& e) {
    throw CheckpointError(CheckpointFailure::kIo, std::string("checkpoint ") + e.what());
  }
}

std::vector<std::uint8_t> ReadCheckpointFile(const std::string& path, std::string_view expected_fingerprint) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    Refuse(err == ENOENT ? CheckpointFailure::kMissing : CheckpointFailure::kIo, path,
           err == ENOENT ? std::string("no such file") : "cannot open: " + SystemReason(err));
  }
  // A started session's state takes about 2 MB; a file beyond this bound is not a checkpoint and is
  // refused before it fills the memory (a 2 GB file, /dev/zero).
  constexpr std::size_t kMaxCheckpointBytes = std::size_t{64} << 20;
  const auto too_large = [&] {
    Refuse(CheckpointFailure::kNotACheckpoint, path,
           "larger than " + std::to_string(kMaxCheckpointBytes) + " bytes, the most a checkpoint takes");
  };
  std::string bytes;
  struct stat st {};
  if (::fstat(fd, &st) == 0 && st.st_size > 0) {
    if (static_cast<std::uint64_t>(st.st_size) > kMaxCheckpointBytes) {
      ::close(fd);
      too_large();
    }
    bytes.reserve(static_cast<std::size_t>(st.st_size));
  }
  const detail::ReadOutcome read = detail::ReadToEnd(fd, kMaxCheckpointBytes, bytes);
  ::close(fd);
  if (read.error != 0) Refuse(CheckpointFailure::kIo, path, "cannot read: " + SystemReason(read.error));
  if (read.too_large) too_large();
  return DecodeCheckpoint({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()}, expected_fingerprint,
                          path);
}

}  // namespace heft
