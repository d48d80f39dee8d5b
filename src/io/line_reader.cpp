/// @file
/// The bounded line reader: one reusable buffer of at most max_line_bytes plus one chunk, refilled
/// with read(2); a line is a view into it.

#include "heft/io/line_reader.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

namespace heft {

LogFormatError::LogFormatError(std::string file, std::size_t line, std::size_t column, std::string field,
                               const std::string& what)
    : std::runtime_error(what), file_(std::move(file)), line_(line), column_(column), field_(std::move(field)) {}

namespace {

/// Bytes asked of one read(2).
constexpr std::size_t kChunkSize = std::size_t{1} << 20;
/// With a stop flag: the longest wait for input before the flag is looked at again (ms).
constexpr int kStopPollMs = 50;

}  // namespace

struct LineReader::Impl {
  int fd = -1;
  bool owns_fd = false;
  LineReaderOptions options;
  std::vector<char> buffer;
  std::size_t begin = 0;     ///< start of the unread data in `buffer`
  std::size_t end = 0;       ///< end of the valid data
  std::size_t scanned = 0;   ///< [begin, scanned) holds no '\n'
  std::size_t bytes_in = 0;  ///< bytes read from the input so far
  std::size_t line_number = 0;
  bool eof = false;
  std::string failure;  ///< set once a line was too long: every later Next() throws it again

  ~Impl() {
    if (owns_fd && fd >= 0) ::close(fd);
  }

  [[noreturn]] void TooLong(const std::string& name) {
    failure = name + ":" + std::to_string(line_number + 1) + ": line longer than " +
              std::to_string(options.max_line_bytes) +
              " bytes, the longest heft reads (not a text file of rows? a log row takes under 2 KiB; "
              "docs/log_format.md, \"Limits\")";
    throw LineTooLongError(name, line_number + 1, 0, "", failure);
  }

  void Refill(const std::string& name) {
    if (begin > 0) {
      const std::size_t tail = end - begin;
      if (tail > 0) std::memmove(buffer.data(), buffer.data() + begin, tail);
      scanned -= begin;
      end = tail;
      begin = 0;
    }
    if (buffer.size() - end < kChunkSize) buffer.resize(end + kChunkSize);
    for (;;) {
      if (options.stop != nullptr) {
        // A stop flag set before the read began (the signal came between two reads) would not
        // interrupt a read that then blocks: wait for input in slices of kStopPollMs, looking at
        // the flag before and after each, so a stop is seen within one slice whenever it comes.
        if (*options.stop != 0) {
          eof = true;
          return;
        }
        pollfd p{fd, POLLIN, 0};
        const int ready = ::poll(&p, 1, kStopPollMs);
        if (ready == 0 || (ready < 0 && errno == EINTR)) continue;  // the flag is looked at again
      }
      const ssize_t n = ::read(fd, buffer.data() + end, buffer.size() - end);
      if (n > 0) {
        end += static_cast<std::size_t>(n);
        bytes_in += static_cast<std::size_t>(n);
        return;
      }
      if (n == 0) {
        eof = true;
        return;
      }
      if (errno == EINTR) {
        if (options.stop != nullptr && *options.stop != 0) {
          eof = true;
          return;
        }
        continue;
      }
      const int err = errno;
      throw LogFormatError(name, 0, 0, "", name + ": read error: " + std::strerror(err));
    }
  }
};

LineReader::LineReader(const std::string& path, LineReaderOptions options)
    : impl_(std::make_unique<Impl>()),
      name_(!options.display_name.empty() ? options.display_name : path == "-" ? "stdin" : path) {
  impl_->options = options;
  if (path == "-") {
    impl_->fd = STDIN_FILENO;
  } else {
    impl_->fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (impl_->fd < 0) {
      const int err = errno;
      throw LogFormatError(name_, 0, 0, "", name_ + ": cannot open: " + std::strerror(err));
    }
    impl_->owns_fd = true;
  }
  if (impl_->options.max_line_bytes == 0) impl_->options.max_line_bytes = kDefaultMaxLineBytes;
}

LineReader::LineReader(int fd, std::string name, LineReaderOptions options)
    : impl_(std::make_unique<Impl>()), name_(std::move(name)) {
  impl_->options = options;
  impl_->fd = fd;
  if (impl_->options.max_line_bytes == 0) impl_->options.max_line_bytes = kDefaultMaxLineBytes;
}

LineReader::~LineReader() = default;

std::size_t LineReader::bytes_consumed() const noexcept { return impl_->bytes_in - (impl_->end - impl_->begin); }

std::size_t LineReader::line_number() const noexcept { return impl_->line_number; }

bool LineReader::HasBufferedLine() const noexcept {
  const Impl& im = *impl_;
  if (im.eof || !im.failure.empty()) return true;
  return im.scanned < im.end && std::memchr(im.buffer.data() + im.scanned, '\n', im.end - im.scanned) != nullptr;
}

bool LineReader::Next(TextLine& line) {
  Impl& im = *impl_;
  if (!im.failure.empty()) throw LineTooLongError(name_, im.line_number + 1, 0, "", im.failure);
  for (;;) {
    const char* data = im.buffer.data();
    if (im.scanned < im.end) {
      const void* nl = std::memchr(data + im.scanned, '\n', im.end - im.scanned);
      if (nl != nullptr) {
        const char* b = data + im.begin;
        const char* e = static_cast<const char*>(nl);
        if (static_cast<std::size_t>(e - b) > im.options.max_line_bytes) im.TooLong(name_);
        im.begin = static_cast<std::size_t>(e - data) + 1;
        im.scanned = im.begin;
        if (e != b && e[-1] == '\r') --e;
        line.text = std::string_view(b, static_cast<std::size_t>(e - b));
        line.number = ++im.line_number;
        line.terminated = true;
        return true;
      }
      im.scanned = im.end;
    }
    if (im.end - im.begin > im.options.max_line_bytes) im.TooLong(name_);
    if (im.eof) {
      if (im.begin == im.end) return false;
      const char* b = data + im.begin;
      const char* e = data + im.end;
      if (e != b && e[-1] == '\r') --e;
      im.begin = im.scanned = im.end;
      line.text = std::string_view(b, static_cast<std::size_t>(e - b));
      line.number = ++im.line_number;
      line.terminated = false;
      return true;
    }
    im.Refill(name_);
  }
}

// ---------------------------------------------------------------------------------------------------------------------

std::size_t FirstInvalidUtf8(std::string_view text) noexcept {
  const auto* s = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    // ASCII runs, eight bytes at a time where aligned data allow.
    while (i + 8 <= n) {
      std::uint64_t word;
      std::memcpy(&word, s + i, 8);
      if ((word & 0x8080808080808080ULL) != 0) break;
      i += 8;
    }
    if (i >= n) break;
    const unsigned char c = s[i];
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte (RFC 3629, table 3-7)
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;  // at most U+10FFFF
    } else {
      return i;  // a continuation byte, an overlong lead (C0, C1) or F5..FF
    }
    if (i + len > n) return i;
    if (s[i + 1] < lo || s[i + 1] > hi) return i;
    for (std::size_t k = 2; k < len; ++k) {
      if (s[i + k] < 0x80 || s[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

bool IsValidUtf8(std::string_view text) noexcept { return FirstInvalidUtf8(text) == std::string_view::npos; }

std::string PrintableText(std::string_view text, std::size_t max_bytes) {
  static const char kHex[] = "0123456789ABCDEF";
  const bool cut = text.size() > max_bytes;
  if (cut) text = text.substr(0, max_bytes);
  std::string out;
  out.reserve(text.size() + 8);
  while (!text.empty()) {
    const std::size_t bad = FirstInvalidUtf8(text);
    const std::string_view good = text.substr(0, bad);
    for (const char ch : good) {
      const auto c = static_cast<unsigned char>(ch);
      if (c < 0x20 || c == 0x7F) {
        out += "\\x";
        out += kHex[c >> 4];
        out += kHex[c & 15];
      } else {
        out += ch;
      }
    }
    if (bad == std::string_view::npos) break;
    const auto c = static_cast<unsigned char>(text[bad]);
    out += "\\x";
    out += kHex[c >> 4];
    out += kHex[c & 15];
    text.remove_prefix(bad + 1);
  }
  if (cut) out += "...";
  return out;
}

std::string ReadBoundedFile(const std::string& path, std::size_t max_bytes, const char* what) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    throw LogFormatError(path, 0, 0, "", path + ": cannot open the " + what + " (" + std::strerror(err) + ")");
  }
  std::string content;
  char chunk[65536];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw LogFormatError(path, 0, 0, "", path + ": cannot read the " + what + " (" + std::strerror(err) + ")");
    }
    if (n == 0) break;
    if (content.size() + static_cast<std::size_t>(n) > max_bytes) {
      ::close(fd);
      throw LogFormatError(path, 0, 0, "", path + ": the " + what + " is larger than " + std::to_string(max_bytes) +
                                               " bytes, the most heft reads (docs/log_format.md, \"Limits\")");
    }
    content.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(fd);
  return content;
}

}  // namespace heft
