#pragma once
// What the MCAP and ROS 1 bag readers share (internal to io): the little-endian integers of both
// formats, opening the bag, the place a message names, and LZ4-frame chunks. Each reader keeps its
// own record names and the field names of its errors.
#include <fcntl.h>
#include <lz4frame.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

#include "heft/io/mcap_reader.hpp"

namespace heft::detail {

/// The unsigned little-endian integer of `bytes` bytes at `p`.
inline std::uint64_t LittleEndian(const unsigned char* p, std::size_t bytes) noexcept {
  std::uint64_t v = 0;
  for (std::size_t i = bytes; i-- > 0;) v = (v << 8) | p[i];
  return v;
}

/// Opens the bag at `path` for reading and sets `size` to its length in bytes.
/// @throws McapError "<path>: cannot open: <reason>", or "<path>: not a regular file<detail>".
inline int OpenBagFile(const std::string& path, const std::string& not_regular_detail, std::uint64_t& size) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw McapError(path, 0, "", "", path + ": cannot open: " + std::strerror(errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw McapError(path, 0, "", "", path + ": not a regular file" + not_regular_detail);
  }
  size = static_cast<std::uint64_t>(st.st_size);
  return fd;
}

/// Where a record is: "<path>: byte <offset> (<record>)" at the top level, or inside the chunk at
/// byte `chunk_at` (> 0) "<path>: <chunk> at byte <chunk_at>, byte <offset> of its records (<record>)".
inline std::string BagPlace(const std::string& path, std::string_view chunk, std::uint64_t chunk_at,
                            std::uint64_t offset, std::string_view record) {
  if (chunk_at > 0) {
    return path + ": " + std::string(chunk) + " at byte " + std::to_string(chunk_at) + ", byte " +
           std::to_string(offset) + " of its records (" + std::string(record) + ")";
  }
  return path + ": byte " + std::to_string(offset) + " (" + std::string(record) + ")";
}

/// What DecompressLz4Frames did: `produced` bytes; on failure a message ("lz4: …", or "the lz4
/// data decompress to more than the <cap> bytes the chunk declares" with `too_large`).
struct Lz4Outcome {
  std::size_t produced = 0;
  std::string message;     ///< empty: the frames decompressed
  bool too_large = false;  ///< they hold more than `cap` bytes
  bool cut_short = false;  ///< the last frame is incomplete ("lz4: the frame is cut short")
};

/// Decompresses the LZ4 frames (the frame format, liblz4's frame API) of src[0, n) into dst[0, cap).
inline Lz4Outcome DecompressLz4Frames(const unsigned char* src, std::size_t n, unsigned char* dst, std::size_t cap) {
  Lz4Outcome out;
  LZ4F_dctx* ctx = nullptr;
  if (LZ4F_isError(LZ4F_createDecompressionContext(&ctx, LZ4F_VERSION)) != 0) {
    out.message = "lz4: cannot create a decompression context";
    return out;
  }
  struct Free {
    LZ4F_dctx* c;
    ~Free() { LZ4F_freeDecompressionContext(c); }
  } free_ctx{ctx};
  std::size_t left = n;
  while (left > 0 || out.produced < cap) {
    std::size_t dst_size = cap - out.produced, src_size = left;
    const std::size_t r = LZ4F_decompress(ctx, dst + out.produced, &dst_size, src, &src_size, nullptr);
    if (LZ4F_isError(r) != 0) {
      out.message = std::string("lz4: ") + LZ4F_getErrorName(r);
      return out;
    }
    out.produced += dst_size;
    src += src_size;
    left -= src_size;
    if (r == 0 && left == 0) break;  // the last frame is complete
    if (dst_size == 0 && src_size == 0) {
      if (out.produced == cap && r != 0) {
        out.too_large = true;
        out.message = "the lz4 data decompress to more than the " + std::to_string(cap) + " bytes the chunk declares";
      } else {
        out.cut_short = true;
        out.message = "lz4: the frame is cut short";
      }
      return out;
    }
  }
  return out;
}

}  // namespace heft::detail
