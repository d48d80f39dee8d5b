#pragma once
/// @file
/// Reader of ROS 1 bags (format 2.0, http://wiki.ros.org/Bags/Format/2.0): the "#ROSBAG V2.0" line,
/// then records of a length-prefixed header (length-prefixed "name=value" fields, `op` their type)
/// and length-prefixed data — the bag header, chunks (none, bz2 or lz4 compressed) holding
/// connection and message records, index data, and after `index_pos` the connections and chunk
/// infos. Messages are read in file order, one chunk in memory at a time; the connections come from
/// the index section. The same bounds as McapReader: every length checked against what remains, a
/// chunk only within McapLimits::max_chunk_bytes and decompressing to exactly its declared size.
/// Errors are McapError (a LogFormatError) naming the file, the record's byte offset, its op and
/// the field.
///
/// The channel and message types are McapReader's: a channel is a connection (`id` its `conn`,
/// `schema_name` its message type, e.g. "geometry_msgs/WrenchStamped", `message_encoding` "ros1"),
/// a message's log_time is its record's `time` in ns.

#include <memory>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "heft/io/mcap_reader.hpp"

namespace heft {

/// The first line of a ROS 1 bag of format 2.0.
inline constexpr std::string_view kRosbag1Magic{"#ROSBAG V2.0\n"};

/// True if `path` is a regular file that starts with kRosbag1Magic.
bool HasRosbag1Magic(const std::string& path);

/// True if `path` is a regular file that starts with "#ROSBAG V": a ROS 1 bag of any format version
/// (heft reads 2.0 only, HasRosbag1Magic).
bool HasAnyRosbagMagic(const std::string& path);

class Rosbag1Reader {
 public:
  /// Opens `path`, checks the version line and the bag header, and reads the connections of the
  /// index section. @throws McapError: not a bag of format 2.0, a bag never closed (index_pos 0:
  /// `rosbag reindex` repairs it), a malformed record.
  explicit Rosbag1Reader(const std::string& path, McapLimits limits = {});
  ~Rosbag1Reader();
  Rosbag1Reader(const Rosbag1Reader&) = delete;
  Rosbag1Reader& operator=(const Rosbag1Reader&) = delete;

  const std::vector<McapChannel>& Channels() const noexcept;
  /// Next returns only messages of these connections (empty set: all).
  void SelectChannels(std::set<std::uint16_t> ids);
  /// The next message in file order; false at the end of the data. @throws McapError.
  bool Next(McapMessage& message);
  /// "FILE: byte N (message data)" or "FILE: chunk at byte M, byte N of its records (message data)".
  std::string Where(const McapMessage& message) const;
  const std::string& path() const noexcept;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace heft
