// libFuzzer target: sensor-frame and joint-space CSV logs read from a file by heft::LogReader
// (the path `heft estimate` takes), and the same file through heft::LineReader with a short line
// limit. The first byte selects the options: bit 0 strict, bits 1-2 the joint count the reader is
// told to expect (0: from the header, 6, 7, 12), bits 3-4 the LineReader's limit (16, 64, 256, 4096 bytes),
// bits 5-6 a column map (none, the plotjuggler preset, the headerless ros2-wrench preset, explicit
// items with factors and sums); bit 7: the input's first line is also parsed as a --columns SPEC.
#include <cmath>
#include <cstdio>
#include <string_view>

#include "fuzz_util.hpp"
#include "heft/io/csv_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::uint8_t sel = heft_fuzz::TakeSelector(data, size);
  const std::string path = heft_fuzz::WriteTempFile(data, size, ".csv");
  heft::LogReaderOptions options;
  options.strict = (sel & 1) != 0;
  options.max_stored_errors = 8;
  static constexpr int kJoints[4] = {0, 6, 7, 12};
  options.joint_count = kJoints[(sel >> 1) & 3];
  static const char* const kMaps[4] = {"", "plotjuggler", "ros2-wrench",
                                       "t=a+b*1e-9,fx=\"f, x\"*-2,fy=#3,q1=#2*0.5,wx=w+#4"};
  options.columns = heft::ParseColumnMap(kMaps[(sel >> 5) & 3]);
  if ((sel & 0x80) != 0) {
    std::size_t end = 0;
    while (end < size && data[end] != '\n') ++end;
    try {
      const heft::ColumnMap m = heft::ParseColumnMap(std::string_view(reinterpret_cast<const char*>(data), end));
      (void)m.headerless();
    } catch (const heft::ColumnMapError& e) {
      (void)e.what();
    }
  }
  try {
    heft::LogReader reader(path, options);
    heft::LogSample sample;
    double last_t = -INFINITY;
    while (reader.Next(sample)) {
      // The documented contract: usable rows have finite values and strictly increasing times.
      if (!std::isfinite(sample.t) || !(sample.t > last_t) || !sample.wrench.allFinite()) std::abort();
      last_t = sample.t;
    }
    if (reader.rows_skipped() < reader.errors().size()) std::abort();
    // Every message goes into JSON: it must be UTF-8, whatever the bytes of the row.
    for (const heft::RowError& e : reader.errors()) {
      if (!heft::IsValidUtf8(e.message)) std::abort();
    }
  } catch (const heft::LogFormatError& e) {
    if (!heft::IsValidUtf8(e.what())) std::abort();
  }
  // The line reader: lines within the limit, numbered in order, only the last one unterminated.
  static constexpr std::size_t kLimits[4] = {16, 64, 256, 4096};
  heft::LineReaderOptions lo;
  lo.max_line_bytes = kLimits[(sel >> 3) & 3];
  try {
    heft::LineReader lines(path, lo);
    heft::TextLine line;
    std::size_t number = 0;
    bool ended = false;
    while (lines.Next(line)) {
      if (ended || line.number != ++number || line.text.size() > lo.max_line_bytes) std::abort();
      ended = !line.terminated;
      if (!heft::IsValidUtf8(heft::PrintableText(line.text))) std::abort();
    }
    if (lines.bytes_consumed() != size) std::abort();
  } catch (const heft::LineTooLongError&) {
  }
  std::remove(path.c_str());
  return 0;
}
