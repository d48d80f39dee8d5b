#pragma once
// Whether a path is a regular file whose first bytes are `magic`: how the bag readers recognise
// their formats by content rather than by extension. A file that cannot be opened or is shorter
// than `magic` is not one. Internal to io.
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>
#include <string_view>

namespace heft::detail {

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

}  // namespace heft::detail
