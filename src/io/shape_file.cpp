#include "heft/io/shape_file.hpp"

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "heft/core/number_text.hpp"

namespace heft {

namespace {

/// A shape file of more than this is refused (a payload's mesh is megabytes).
constexpr std::size_t kMaxShapeBytes = std::size_t{1} << 30;
/// A shape larger than this across is not a wrist payload in metres.
constexpr double kMaxExtent = 5.0;


[[noreturn]] void Fail(const std::string& path, std::size_t line, const std::string& field, const std::string& what) {
  std::string msg = path + ":";
  if (line > 0) msg += std::to_string(line) + ":";
  msg += " ";
  if (!field.empty()) msg += "field '" + field + "': ";
  throw ShapeFormatError(path, line, 0, field, msg + what);
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> Tokens(const std::string& line) {
  std::vector<std::string> out;
  std::istringstream in(line);
  std::string t;
  while (in >> t) out.push_back(t);
  return out;
}

/// A finite number, or an error naming the field.
double ParseNumber(const std::string& path, std::size_t line, const std::string& field, const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(begin, &end);
  if (text.empty() || end == begin || *end != '\0') Fail(path, line, field, "not a number: '" + text + "'");
  if (errno == ERANGE || !std::isfinite(v)) Fail(path, line, field, "not a finite number: '" + text + "'");
  return v;
}

/// A non-negative integer (a count or an index).
long long ParseInteger(const std::string& path, std::size_t line, const std::string& field, const std::string& text) {
  const char* begin = text.c_str();
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(begin, &end, 10);
  if (text.empty() || end == begin || *end != '\0' || errno == ERANGE) {
    Fail(path, line, field, "not an integer: '" + text + "'");
  }
  return v;
}

struct Mesh {
  std::vector<Vec3> points;
  std::vector<std::array<std::uint32_t, 3>> triangles;
};

/// Fan triangulation of one polygon (indices already checked).
void AddPolygon(Mesh& mesh, const std::vector<std::uint32_t>& poly) {
  for (std::size_t k = 1; k + 1 < poly.size(); ++k) mesh.triangles.push_back({poly[0], poly[k], poly[k + 1]});
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, 0, "", "cannot open shape file");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) Fail(path, 0, "", "cannot read shape file");
  if (static_cast<std::size_t>(size) > kMaxShapeBytes) {
    Fail(path, 0, "", "larger than 1 GiB: not a payload's shape (refused)");
  }
  in.seekg(0, std::ios::beg);
  std::string data(static_cast<std::size_t>(size), '\0');
  if (size > 0 && !in.read(data.data(), size)) Fail(path, 0, "", "cannot read shape file");
  return data;
}

/// Lines of a text buffer (without their '\n' and any '\r'), 1-based numbering by the caller.
std::vector<std::string> Lines(std::string_view data, std::size_t from = 0) {
  std::vector<std::string> lines;
  std::size_t start = from;
  while (start < data.size()) {
    std::size_t end = data.find('\n', start);
    if (end == std::string_view::npos) end = data.size();
    std::string l(data.substr(start, end - start));
    if (!l.empty() && l.back() == '\r') l.pop_back();
    lines.push_back(std::move(l));
    start = end + 1;
  }
  return lines;
}

// ---------------------------------------------------------------- OBJ

void ReadObj(const std::string& path, const std::string& data, Mesh& mesh) {
  const std::vector<std::string> lines = Lines(data);
  std::vector<std::pair<std::size_t, std::vector<long long>>> faces;  // line, raw indices
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::size_t ln = i + 1;
    std::string line = lines[i];
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    const std::vector<std::string> t = Tokens(line);
    if (t.empty()) continue;
    if (t[0] == "v") {
      if (t.size() != 4 && t.size() != 5 && t.size() != 7) {
        Fail(path, ln, "v", "expected 'v x y z' (optionally w, or r g b), got " + std::to_string(t.size() - 1) +
                                " numbers");
      }
      Vec3 p;
      static const char* kNames[3] = {"v.x", "v.y", "v.z"};
      for (int k = 0; k < 3; ++k) p[k] = ParseNumber(path, ln, kNames[k], t[static_cast<std::size_t>(k + 1)]);
      if (t.size() == 5) {
        const double w = ParseNumber(path, ln, "v.w", t[4]);
        if (!(w > 0.0)) Fail(path, ln, "v.w", "must be positive, got " + t[4]);
        p /= w;
      } else if (t.size() == 7) {
        for (int k = 4; k < 7; ++k) (void)ParseNumber(path, ln, "v.color", t[static_cast<std::size_t>(k)]);
      }
      mesh.points.push_back(p);
    } else if (t[0] == "f") {
      if (t.size() < 4) Fail(path, ln, "f", "a face needs at least 3 vertices, got " + std::to_string(t.size() - 1));
      std::vector<long long> idx;
      for (std::size_t k = 1; k < t.size(); ++k) {
        const std::string v = t[k].substr(0, t[k].find('/'));  // "v", "v/vt", "v//vn", "v/vt/vn"
        idx.push_back(ParseInteger(path, ln, "f[" + std::to_string(k) + "]", v));
      }
      faces.emplace_back(ln, std::move(idx));
    }
    // vt, vn, vp, o, g, s, usemtl, mtllib, l, p: not geometry of the solid; ignored.
  }
  const long long n = static_cast<long long>(mesh.points.size());
  for (const auto& [ln, idx] : faces) {
    std::vector<std::uint32_t> poly;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      // 1-based; negative: relative to the vertices defined so far (all of them here: a bound check
      // against the total, which a relative index that reached before the first vertex also fails).
      const long long r = idx[k] < 0 ? n + idx[k] : idx[k] - 1;
      if (idx[k] == 0 || r < 0 || r >= n) {
        Fail(path, ln, "f[" + std::to_string(k + 1) + "]",
             "vertex index " + std::to_string(idx[k]) + " out of range (the file has " + std::to_string(n) +
                 " vertices; indices are 1-based, or negative from the last)");
      }
      poly.push_back(static_cast<std::uint32_t>(r));
    }
    AddPolygon(mesh, poly);
  }
}

// ---------------------------------------------------------------- STL

bool LooksLikeBinaryStl(const std::string& data) {
  if (data.size() < 84) return false;
  std::uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  return 84 + 50ull * count == data.size();
}

void ReadStlBinary(const std::string& path, const std::string& data, Mesh& mesh) {
  if (data.size() < 84) Fail(path, 0, "triangle count", "binary STL shorter than its 84-byte header");
  std::uint32_t count = 0;
  std::memcpy(&count, data.data() + 80, 4);
  if (84 + 50ull * count != data.size()) {
    Fail(path, 0, "triangle count",
         "the header says " + std::to_string(count) + " triangles (" + std::to_string(84 + 50ull * count) +
             " bytes), the file has " + std::to_string(data.size()) + " bytes (truncated or not a binary STL)");
  }
  std::map<std::array<float, 3>, std::uint32_t> index;
  for (std::uint32_t t = 0; t < count; ++t) {
    const std::size_t base = 84 + 50ull * t + 12;  // after the normal
    std::array<std::uint32_t, 3> tri{};
    for (int v = 0; v < 3; ++v) {
      std::array<float, 3> f{};
      std::memcpy(f.data(), data.data() + base + 12 * v, 12);
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(f[static_cast<std::size_t>(k)])) {
          Fail(path, 0, std::string("vertex.") + "xyz"[k],
               "triangle " + std::to_string(t + 1) + ", vertex " + std::to_string(v + 1) + " (byte " +
                   std::to_string(base + 12 * v + 4 * k) + "): not finite");
        }
      }
      const auto [it, inserted] = index.emplace(f, static_cast<std::uint32_t>(mesh.points.size()));
      if (inserted) mesh.points.emplace_back(f[0], f[1], f[2]);
      tri[static_cast<std::size_t>(v)] = it->second;
    }
    mesh.triangles.push_back(tri);
  }
}

void ReadStlAscii(const std::string& path, const std::string& data, Mesh& mesh) {
  const std::vector<std::string> lines = Lines(data);
  std::map<std::array<double, 3>, std::uint32_t> index;
  std::vector<std::uint32_t> loop;
  std::size_t loop_line = 0;
  bool in_solid = false, ended = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::size_t ln = i + 1;
    const std::vector<std::string> t = Tokens(lines[i]);
    if (t.empty()) continue;
    const std::string key = Lower(t[0]);
    if (key == "solid") {
      if (in_solid) Fail(path, ln, "solid", "'solid' inside a solid (a missing 'endsolid')");
      in_solid = true;
      ended = false;
    } else if (!in_solid) {
      Fail(path, ln, key, "expected 'solid NAME' first");
    } else if (key == "facet") {
      if (t.size() != 5 || Lower(t[1]) != "normal") Fail(path, ln, "facet", "expected 'facet normal nx ny nz'");
      for (int k = 0; k < 3; ++k) {
        (void)ParseNumber(path, ln, std::string("facet normal.") + "xyz"[k], t[static_cast<std::size_t>(k + 2)]);
      }
    } else if (key == "outer") {
      loop.clear();
      loop_line = ln;
    } else if (key == "vertex") {
      if (t.size() != 4) Fail(path, ln, "vertex", "expected 'vertex x y z', got " + std::to_string(t.size() - 1) + " numbers");
      std::array<double, 3> p{};
      for (int k = 0; k < 3; ++k) {
        p[static_cast<std::size_t>(k)] =
            ParseNumber(path, ln, std::string("vertex.") + "xyz"[k], t[static_cast<std::size_t>(k + 1)]);
      }
      const auto [it, inserted] = index.emplace(p, static_cast<std::uint32_t>(mesh.points.size()));
      if (inserted) mesh.points.emplace_back(p[0], p[1], p[2]);
      loop.push_back(it->second);
    } else if (key == "endloop") {
      if (loop.size() < 3) {
        Fail(path, loop_line, "outer loop", "a facet needs 3 vertices, got " + std::to_string(loop.size()));
      }
      AddPolygon(mesh, loop);
      loop.clear();
    } else if (key == "endfacet") {
    } else if (key == "endsolid") {
      in_solid = false;
      ended = true;
    } else {
      Fail(path, ln, key, "unknown keyword (expected facet, outer loop, vertex, endloop, endfacet, endsolid)");
    }
  }
  if (!ended) Fail(path, lines.size(), "endsolid", "missing (the file ends inside a solid: truncated?)");
}

// ---------------------------------------------------------------- PLY

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool PlyTypeOf(const std::string& name, PlyType& t) {
  static const std::map<std::string, PlyType> kTypes = {
      {"char", PlyType::kInt8},     {"int8", PlyType::kInt8},      {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},   {"short", PlyType::kInt16},    {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16}, {"uint16", PlyType::kUint16},  {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},   {"uint", PlyType::kUint32},    {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32}, {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  const auto it = kTypes.find(name);
  if (it == kTypes.end()) return false;
  t = it->second;
  return true;
}

std::size_t PlySize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8: return 1;
    case PlyType::kInt16:
    case PlyType::kUint16: return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32: return 4;
    case PlyType::kFloat64: return 8;
  }
  return 0;
}

bool PlyIsInteger(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

struct PlyProperty {
  std::string name;
  bool list = false;
  PlyType count_type = PlyType::kUint8;
  PlyType type = PlyType::kFloat32;
};

struct PlyElement {
  std::string name;
  std::size_t count = 0;
  std::size_t header_line = 0;
  std::vector<PlyProperty> properties;
};

/// Binary cursor over the body of a PLY file.
struct PlyBinary {
  const std::string& path;
  const std::string& data;
  std::size_t pos;
  bool big_endian;
  double Read(PlyType t, const std::string& what) {
    const std::size_t n = PlySize(t);
    if (pos + n > data.size()) {
      Fail(path, 0, what, "truncated: the data ends at byte " + std::to_string(data.size()) + " (reading byte " +
                              std::to_string(pos) + ")");
    }
    unsigned char b[8];
    std::memcpy(b, data.data() + pos, n);
    const bool host_big = [] {
      const std::uint16_t one = 1;
      unsigned char c;
      std::memcpy(&c, &one, 1);
      return c == 0;
    }();
    if (big_endian != host_big) std::reverse(b, b + n);
    pos += n;
    switch (t) {
      case PlyType::kInt8: return static_cast<double>(static_cast<std::int8_t>(b[0]));
      case PlyType::kUint8: return b[0];
      case PlyType::kInt16: { std::int16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::kUint16: { std::uint16_t v; std::memcpy(&v, b, 2); return v; }
      case PlyType::kInt32: { std::int32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kUint32: { std::uint32_t v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kFloat32: { float v; std::memcpy(&v, b, 4); return v; }
      case PlyType::kFloat64: { double v; std::memcpy(&v, b, 8); return v; }
    }
    return 0.0;
  }
};

void ReadPly(const std::string& path, const std::string& data, Mesh& mesh, std::string& format) {
  // Header: lines up to "end_header".
  std::vector<PlyElement> elements;
  std::size_t pos = 0, ln = 0;
  std::string fmt;
  bool ended = false;
  while (pos < data.size()) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string::npos) end = data.size();
    std::string line = data.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = end + 1;
    ++ln;
    const std::vector<std::string> t = Tokens(line);
    if (ln == 1) {
      if (t.size() != 1 || t[0] != "ply") Fail(path, ln, "magic", "expected 'ply' on the first line");
      continue;
    }
    if (t.empty()) continue;
    if (t[0] == "format") {
      if (t.size() != 3 || (t[1] != "ascii" && t[1] != "binary_little_endian" && t[1] != "binary_big_endian")) {
        Fail(path, ln, "format", "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'");
      }
      if (t[2] != "1.0") Fail(path, ln, "format", "version '" + t[2] + "' (heft reads 1.0)");
      fmt = t[1];
    } else if (t[0] == "comment" || t[0] == "obj_info") {
    } else if (t[0] == "element") {
      if (t.size() != 3) Fail(path, ln, "element", "expected 'element NAME COUNT'");
      PlyElement e;
      e.name = t[1];
      e.header_line = ln;
      const long long c = ParseInteger(path, ln, "element " + t[1], t[2]);
      if (c < 0) Fail(path, ln, "element " + t[1], "negative count");
      e.count = static_cast<std::size_t>(c);
      elements.push_back(e);
    } else if (t[0] == "property") {
      if (elements.empty()) Fail(path, ln, "property", "before any 'element'");
      PlyProperty p;
      if (t.size() == 5 && t[1] == "list") {
        p.list = true;
        if (!PlyTypeOf(t[2], p.count_type) || !PlyIsInteger(p.count_type)) {
          Fail(path, ln, "property " + t[4], "list count type '" + t[2] + "' (expected an integer type)");
        }
        if (!PlyTypeOf(t[3], p.type)) Fail(path, ln, "property " + t[4], "unknown type '" + t[3] + "'");
        p.name = t[4];
      } else if (t.size() == 3) {
        if (!PlyTypeOf(t[1], p.type)) Fail(path, ln, "property " + t[2], "unknown type '" + t[1] + "'");
        p.name = t[2];
      } else {
        Fail(path, ln, "property", "expected 'property TYPE NAME' or 'property list COUNT_TYPE TYPE NAME'");
      }
      elements.back().properties.push_back(p);
    } else if (t[0] == "end_header") {
      ended = true;
      break;
    } else {
      Fail(path, ln, t[0], "unknown header keyword");
    }
  }
  if (!ended) Fail(path, ln, "end_header", "missing (the header never ends)");
  if (fmt.empty()) Fail(path, 2, "format", "missing");
  format = "ply " + fmt;

  // Which element holds the points and which the faces, and where x, y, z are.
  const PlyElement* vertex = nullptr;
  for (const PlyElement& e : elements) {
    if (e.name == "vertex") vertex = &e;
  }
  if (!vertex) Fail(path, 0, "element vertex", "missing from the header");
  int ix = -1, iy = -1, iz = -1;
  for (std::size_t k = 0; k < vertex->properties.size(); ++k) {
    const PlyProperty& p = vertex->properties[k];
    if (p.list) continue;
    if (p.name == "x") ix = static_cast<int>(k);
    if (p.name == "y") iy = static_cast<int>(k);
    if (p.name == "z") iz = static_cast<int>(k);
  }
  for (const auto& [idx, name] : {std::pair{ix, "x"}, std::pair{iy, "y"}, std::pair{iz, "z"}}) {
    if (idx < 0) Fail(path, vertex->header_line, std::string("vertex.") + name, "no such property in the header");
  }
  const std::size_t first_vertex = mesh.points.size();
  std::vector<std::pair<std::size_t, std::vector<long long>>> faces;  // line (ascii) or 0, indices

  if (fmt == "ascii") {
    const std::vector<std::string> body = Lines(data, std::min(pos, data.size()));
    std::size_t row = 0;
    auto next = [&](const PlyElement& e, std::size_t i) -> std::pair<std::size_t, std::vector<std::string>> {
      while (row < body.size()) {
        std::vector<std::string> t = Tokens(body[row]);
        ++row;
        if (!t.empty()) return {ln + row, t};
      }
      Fail(path, ln + row, e.name, "truncated: " + std::to_string(i) + " of " + std::to_string(e.count) + " " +
                                       e.name + " lines");
    };
    for (const PlyElement& e : elements) {
      for (std::size_t i = 0; i < e.count; ++i) {
        const auto [at, t] = next(e, i);
        std::size_t k = 0;
        Vec3 p = Vec3::Zero();
        std::vector<long long> idx;
        for (const PlyProperty& prop : e.properties) {
          const std::string field = e.name + "." + prop.name;
          if (k >= t.size()) Fail(path, at, field, "missing (the line has " + std::to_string(t.size()) + " values)");
          if (prop.list) {
            const long long n = ParseInteger(path, at, field + ".count", t[k++]);
            if (n < 0) Fail(path, at, field + ".count", "negative");
            if (k + static_cast<std::size_t>(n) > t.size()) {
              Fail(path, at, field, "the list says " + std::to_string(n) + " values, the line has " +
                                        std::to_string(t.size() - k));
            }
            for (long long j = 0; j < n; ++j) {
              const std::string f = field + "[" + std::to_string(j) + "]";
              if (e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
                idx.push_back(ParseInteger(path, at, f, t[k]));
              } else {
                (void)ParseNumber(path, at, f, t[k]);
              }
              ++k;
            }
          } else {
            const double v = ParseNumber(path, at, field, t[k++]);
            if (&e == vertex) {
              if (prop.name == "x") p.x() = v;
              if (prop.name == "y") p.y() = v;
              if (prop.name == "z") p.z() = v;
            }
          }
        }
        if (k != t.size()) {
          Fail(path, at, e.name, "expected " + std::to_string(k) + " values, the line has " + std::to_string(t.size()));
        }
        if (&e == vertex) mesh.points.push_back(p);
        if (e.name == "face") faces.emplace_back(at, std::move(idx));
      }
    }
  } else {
    PlyBinary in{path, data, pos, fmt == "binary_big_endian"};
    for (const PlyElement& e : elements) {
      for (std::size_t i = 0; i < e.count; ++i) {
        Vec3 p = Vec3::Zero();
        std::vector<long long> idx;
        for (const PlyProperty& prop : e.properties) {
          const std::string field = e.name + "[" + std::to_string(i) + "]." + prop.name;
          if (prop.list) {
            const double n = in.Read(prop.count_type, field + ".count");
            if (n < 0) Fail(path, 0, field + ".count", "negative (byte " + std::to_string(in.pos) + ")");
            for (long long j = 0; j < static_cast<long long>(n); ++j) {
              const double v = in.Read(prop.type, field);
              if (e.name == "face" && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
                if (!PlyIsInteger(prop.type) && v != std::floor(v)) {
                  Fail(path, 0, field, "not an integer index (byte " + std::to_string(in.pos) + ")");
                }
                idx.push_back(static_cast<long long>(v));
              }
            }
          } else {
            const double v = in.Read(prop.type, field);
            if (&e == vertex) {
              if (!std::isfinite(v)) Fail(path, 0, field, "not finite (byte " + std::to_string(in.pos) + ")");
              if (prop.name == "x") p.x() = v;
              if (prop.name == "y") p.y() = v;
              if (prop.name == "z") p.z() = v;
            }
          }
        }
        if (&e == vertex) mesh.points.push_back(p);
        if (e.name == "face") faces.emplace_back(0, std::move(idx));
      }
    }
    if (in.pos != data.size()) {
      Fail(path, 0, "", std::to_string(data.size() - in.pos) + " bytes after the last element the header declares");
    }
  }
  const long long n = static_cast<long long>(mesh.points.size() - first_vertex);
  std::size_t fi = 0;
  for (const auto& [at, idx] : faces) {
    if (idx.size() < 3) {
      Fail(path, at, "face[" + std::to_string(fi) + "].vertex_indices",
           "a face needs at least 3 vertices, got " + std::to_string(idx.size()));
    }
    std::vector<std::uint32_t> poly;
    for (std::size_t k = 0; k < idx.size(); ++k) {
      if (idx[k] < 0 || idx[k] >= n) {
        Fail(path, at, "face[" + std::to_string(fi) + "].vertex_indices[" + std::to_string(k) + "]",
             "vertex index " + std::to_string(idx[k]) + " out of range (0.." + std::to_string(n - 1) + ")");
      }
      poly.push_back(static_cast<std::uint32_t>(first_vertex + static_cast<std::size_t>(idx[k])));
    }
    AddPolygon(mesh, poly);
    ++fi;
  }
}

// ---------------------------------------------------------------- the solid

/// Closed and consistently oriented: every directed edge once, its reverse once. Else a reason.
std::string ClosedMeshProblem(const Mesh& mesh) {
  // Welded by exact position (STL and some PLY repeat a vertex per face).
  std::map<std::array<double, 3>, std::uint32_t> weld;
  std::vector<std::uint32_t> id(mesh.points.size());
  for (std::size_t i = 0; i < mesh.points.size(); ++i) {
    const Vec3& p = mesh.points[i];
    id[i] = weld.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, static_cast<std::uint32_t>(weld.size())).first->second;
  }
  std::map<std::pair<std::uint32_t, std::uint32_t>, int> directed;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = id[t[static_cast<std::size_t>(k)]], b = id[t[static_cast<std::size_t>((k + 1) % 3)]];
      if (a == b) continue;  // a degenerate face adds no edge and no volume
      ++directed[{a, b}];
    }
  }
  std::size_t open = 0, flipped = 0;
  for (const auto& [e, c] : directed) {
    const auto rev = directed.find({e.second, e.first});
    const int r = rev == directed.end() ? 0 : rev->second;
    if (c == 1 && r == 1) continue;
    if (c >= 2 && r == 0) {
      ++flipped;
    } else {
      ++open;
    }
  }
  if (open > 0) return "bounding box (open mesh: " + std::to_string(open) + " boundary or non-manifold edges)";
  if (flipped > 0) return "bounding box (mesh faces oriented inconsistently)";
  return {};
}

Mat4 BoxUnitPseudoInertia(const Vec3& lo, const Vec3& hi) {
  const Vec3 c = 0.5 * (lo + hi);
  const Vec3 h = 0.5 * (hi - lo);
  Mat4 J = Mat4::Zero();
  J.topLeftCorner<3, 3>() = Mat3(Vec3(h.array().square() / 3.0).asDiagonal()) + c * c.transpose();
  J.topRightCorner<3, 1>() = c;
  J.bottomLeftCorner<1, 3>() = c.transpose();
  J(3, 3) = 1.0;
  return J;
}

}  // namespace

ShapeSolid LoadShape(const std::string& path) {
  const std::string data = ReadAll(path);
  const std::size_t dot = path.find_last_of('.');
  const std::string ext = dot == std::string::npos ? "" : Lower(path.substr(dot + 1));
  Mesh mesh;
  ShapeSolid s;
  s.path = path;
  if (ext == "obj") {
    s.format = "obj";
    ReadObj(path, data, mesh);
  } else if (ext == "stl") {
    if (LooksLikeBinaryStl(data) || data.compare(0, 5, "solid") != 0) {
      s.format = "stl binary";
      ReadStlBinary(path, data, mesh);
    } else {
      s.format = "stl ascii";
      ReadStlAscii(path, data, mesh);
    }
  } else if (ext == "ply") {
    ReadPly(path, data, mesh, s.format);
  } else {
    Fail(path, 0, "", "unknown shape format '." + ext + "' (expected .ply, .stl or .obj)");
  }
  if (mesh.points.size() < 4) {
    Fail(path, 0, "", "has " + std::to_string(mesh.points.size()) + " points (a solid needs at least 4)");
  }
  s.triangles = mesh.triangles.size();
  {
    std::map<std::array<double, 3>, int> distinct;
    for (const Vec3& p : mesh.points) distinct.emplace(std::array<double, 3>{p.x(), p.y(), p.z()}, 0);
    s.points = distinct.size();
  }
  s.min = Vec3::Constant(INFINITY);
  s.max = Vec3::Constant(-INFINITY);
  for (const Vec3& p : mesh.points) {
    s.min = s.min.cwiseMin(p);
    s.max = s.max.cwiseMax(p);
  }
  const Vec3 extent = s.max - s.min;
  for (int k = 0; k < 3; ++k) {
    if (!(extent[k] > 0.0)) {
      Fail(path, 0, "", std::string("the points span no extent along ") + "xyz"[k] +
                            " (a flat shape bounds no volume; heft needs the payload's solid)");
    }
  }
  if (extent.maxCoeff() > kMaxExtent) {
    Fail(path, 0, "",
         "the shape is " + ShortText(extent.maxCoeff()) +
             " m across: heft reads metres in the sensor frame (a CAD export in millimetres? scale it by "
             "0.001)");
  }

  if (mesh.triangles.empty()) {
    s.solid = "bounding box (a point cloud)";
  } else {
    s.solid = ClosedMeshProblem(mesh);
  }
  if (s.solid.empty()) {
    // Signed tetrahedra from the box's centre o (for precision), moments relative to o.
    const Vec3 o = 0.5 * (s.min + s.max);
    double V = 0.0;
    Vec3 first = Vec3::Zero();
    Mat3 second = Mat3::Zero();
    for (const auto& t : mesh.triangles) {
      const Vec3 a = mesh.points[t[0]] - o, b = mesh.points[t[1]] - o, c = mesh.points[t[2]] - o;
      const double v = a.dot(b.cross(c)) / 6.0;
      const Vec3 sum = a + b + c;
      V += v;
      first += v * sum / 4.0;
      second += v / 20.0 * (a * a.transpose() + b * b.transpose() + c * c.transpose() + sum * sum.transpose());
    }
    if (V < 0.0) {
      V = -V;
      first = -first;
      second = -second;
    }
    const double box_volume = extent.prod();
    if (!(V > 1e-9 * box_volume)) {
      s.solid = "bounding box (the mesh encloses no volume)";
    } else {
      const Vec3 c = first / V;  // relative to o
      const Mat3 E = second / V;  // E[(x − o)(x − o)ᵀ]
      Mat4 J = Mat4::Zero();
      J.topLeftCorner<3, 3>() = E + o * c.transpose() + c * o.transpose() + o * o.transpose();
      J.topRightCorner<3, 1>() = c + o;
      J.bottomLeftCorner<1, 3>() = (c + o).transpose();
      J(3, 3) = 1.0;
      s.unit_pseudo_inertia = 0.5 * (J + J.transpose());
      s.volume = V;
      s.closed_mesh = true;
      s.solid = "closed mesh";
    }
  }
  if (!s.closed_mesh) {
    s.unit_pseudo_inertia = BoxUnitPseudoInertia(s.min, s.max);
    s.volume = extent.prod();
  }
  return s;
}

}  // namespace heft
