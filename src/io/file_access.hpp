#pragma once
// File reading shared by io's readers (internal to io): recognising a format by its first bytes,
// reading a whole descriptor under a bound, reading a span at an offset. Each returns what happened
// and leaves the message, which names the file and the format, to its caller.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace heft::detail {

/// Whether `path` is a regular file whose first bytes are `magic`: how the bag readers recognise
/// their formats by content rather than by extension. A file that cannot be opened or is shorter
/// than `magic` is not one.
inline bool RegularFileStartsWith(const std::string& path, std::string_view magic) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) return false;
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  std::string head(magic.size(), '\0');
  const ssize_t r = ::pread(fd, head.data(), head.size(), 0);
  ::close(fd);
  return r == static_cast<ssize_t>(head.size()) && head == magic;
}

/// The outcome of a read: done (`error` 0), or the errno of the read that failed.
struct ReadOutcome {
  int error = 0;
  bool too_large = false;  ///< ReadToEnd: the content is longer than its bound
  bool ok() const noexcept { return error == 0 && !too_large; }
};

/// Appends everything `fd` holds from its position to its end to `out`, but stops (`too_large`) as
/// soon as `out` would exceed `max_bytes`, so /dev/zero or a FIFO ends quickly. Retries EINTR; the
/// descriptor stays open.
inline ReadOutcome ReadToEnd(int fd, std::size_t max_bytes, std::string& out) {
  char chunk[65536];
  for (;;) {
    const ssize_t n = ::read(fd, chunk, sizeof chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      return ReadOutcome{errno, false};
    }
    if (n == 0) return {};
    if (out.size() + static_cast<std::size_t>(n) > max_bytes) return ReadOutcome{0, true};
    out.append(chunk, static_cast<std::size_t>(n));
  }
}

/// Reads `n` bytes at `offset` into `out`, retrying EINTR and short reads. Returns how many it read
/// (fewer than `n` when the file ends first) and in `error` the errno of a read that failed.
inline std::size_t ReadAtOffset(int fd, std::uint64_t offset, void* out, std::size_t n, int& error) {
  std::size_t done = 0;
  auto* p = static_cast<unsigned char*>(out);
  error = 0;
  while (done < n) {
    const ssize_t r = ::pread(fd, p + done, n - done, static_cast<off_t>(offset + done));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) {
      error = errno;
      return done;
    }
    if (r == 0) return done;
    done += static_cast<std::size_t>(r);
  }
  return done;
}

}  // namespace heft::detail
