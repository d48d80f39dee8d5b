// LoadShape (--shape): the uniform solid of a closed mesh against independent references in every
// format, the bounding-box fallbacks, and one error per malformed field of each format.
#include "heft/io/shape_file.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
std::string TempPath(const std::string& name) {
  return heft::test::TestTmpPath(name);
}

std::string WriteShape(const std::string& name, const std::string& bytes) {
  const std::string p = TempPath(name);
  std::ofstream(p, std::ios::binary) << bytes;
  return p;
}

/// A closed triangle mesh, outward faces.
struct TestMesh {
  std::vector<Vec3> v;
  std::vector<std::array<int, 3>> f;
};

/// The box [lo, hi] rotated by R about the origin, as 12 outward triangles.
TestMesh BoxMesh(const Vec3& lo, const Vec3& hi, const Mat3& R = Mat3::Identity()) {
  TestMesh m;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p((i & 4) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 1) ? hi.z() : lo.z());
    m.v.push_back(R * p);
  }
  const int quads[6][4] = {{0, 1, 3, 2}, {4, 6, 7, 5}, {0, 4, 5, 1}, {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 5, 7, 3}};
  for (const auto& q : quads) {
    m.f.push_back({q[0], q[1], q[2]});
    m.f.push_back({q[0], q[2], q[3]});
  }
  return m;
}

std::string Obj(const TestMesh& m) {
  std::string s = "# a test mesh\no box\n";
  char buf[128];
  for (const Vec3& p : m.v) {
    std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    s += buf;
  }
  s += "vn 0 0 1\n";
  for (const auto& t : m.f) s += "f " + std::to_string(t[0] + 1) + "//1 " + std::to_string(t[1] + 1) + " " + std::to_string(t[2] + 1) + "\n";
  return s;
}

std::string PlyAscii(const TestMesh& m) {
  std::string s = "ply\nformat ascii 1.0\ncomment test\nelement vertex " + std::to_string(m.v.size()) +
                  "\nproperty float32 red\nproperty double x\nproperty double y\nproperty double z\nelement face " +
                  std::to_string(m.f.size()) + "\nproperty list uchar int vertex_indices\nend_header\n";
  char buf[160];
  for (const Vec3& p : m.v) {
    std::snprintf(buf, sizeof buf, "0.5 %.17g %.17g %.17g\n", p.x(), p.y(), p.z());
    s += buf;
  }
  for (const auto& t : m.f) s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
  return s;
}

template <typename T>
void Put(std::string& s, T v, bool big) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  s.append(reinterpret_cast<const char*>(b), sizeof(T));
}

std::string PlyBinary(const TestMesh& m, bool big) {
  std::string s = std::string("ply\nformat ") + (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex " + std::to_string(m.v.size()) +
                  "\nproperty double x\nproperty double y\nproperty double z\nproperty uchar alpha\nelement face " +
                  std::to_string(m.f.size()) + "\nproperty list uchar uint vertex_indices\nend_header\n";
  for (const Vec3& p : m.v) {
    for (int k = 0; k < 3; ++k) Put<double>(s, p[k], big);
    Put<std::uint8_t>(s, 255, big);
  }
  for (const auto& t : m.f) {
    Put<std::uint8_t>(s, 3, big);
    for (int k = 0; k < 3; ++k) Put<std::uint32_t>(s, static_cast<std::uint32_t>(t[static_cast<std::size_t>(k)]), big);
  }
  return s;
}

std::string StlAscii(const TestMesh& m) {
  std::string s = "solid box\n";
  char buf[160];
  for (const auto& t : m.f) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.v[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      std::snprintf(buf, sizeof buf, "      vertex %.17g %.17g %.17g\n", p.x(), p.y(), p.z());
      s += buf;
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid box\n";
}

std::string StlBinary(const TestMesh& m) {
  std::string s(80, ' ');
  Put<std::uint32_t>(s, static_cast<std::uint32_t>(m.f.size()), false);
  for (const auto& t : m.f) {
    for (int k = 0; k < 3; ++k) Put<float>(s, 0.0f, false);
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = m.v[static_cast<std::size_t>(t[static_cast<std::size_t>(k)])];
      for (int c = 0; c < 3; ++c) Put<float>(s, static_cast<float>(p[c]), false);
    }
    Put<std::uint16_t>(s, 0, false);
  }
  return s;
}

/// The unit-mass pseudo-inertia of the uniform box [lo, hi] rotated by R (analytic).
Mat4 BoxJ(const Vec3& lo, const Vec3& hi, const Mat3& R = Mat3::Identity()) {
  const Vec3 c = R * (0.5 * (lo + hi));
  const Vec3 h = 0.5 * (hi - lo);
  Mat4 J = Mat4::Zero();
  J.topLeftCorner<3, 3>() = R * Mat3(Vec3(h.array().square() / 3.0).asDiagonal()) * R.transpose() + c * c.transpose();
  J.topRightCorner<3, 1>() = c;
  J.bottomLeftCorner<1, 3>() = c.transpose();
  J(3, 3) = 1.0;
  return J;
}

std::string ErrorOfShapeFile(const std::string& path) {
  try {
    LoadShape(path);
  } catch (const ShapeFormatError& e) {
    return e.what();
  }
  return "no error";
}

/// The same rotated, offset box in all six encodings gives its analytic solid.
TEST(ShapeFile, ClosedBoxInEveryFormatGivesItsUniformSolid) {
  const Vec3 lo(-0.02, -0.01, 0.01), hi(0.16, 0.03, 0.05);
  const Mat3 R = Eigen::AngleAxisd(0.4, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  const TestMesh m = BoxMesh(lo, hi, R);
  const Mat4 expected = BoxJ(lo, hi, R);
  const std::vector<std::pair<std::string, std::string>> files = {
      {"box.obj", Obj(m)},           {"box.ply", PlyAscii(m)},      {"box_le.ply", PlyBinary(m, false)},
      {"box_be.ply", PlyBinary(m, true)}, {"box.stl", StlAscii(m)}, {"box_bin.stl", StlBinary(m)}};
  for (const auto& [name, bytes] : files) {
    const ShapeSolid s = LoadShape(WriteShape(name, bytes));
    const double tol = name == "box_bin.stl" ? 1e-6 : 1e-12;  // binary STL holds floats
    EXPECT_TRUE(s.closed_mesh) << name << ": " << s.solid;
    EXPECT_EQ(s.solid, "closed mesh") << name;
    EXPECT_EQ(s.points, 8u) << name;
    EXPECT_EQ(s.triangles, 12u) << name;
    EXPECT_NEAR(s.volume, (hi - lo).prod(), tol) << name;
    EXPECT_LT((s.unit_pseudo_inertia - expected).cwiseAbs().maxCoeff(), tol) << name << "\n" << s.unit_pseudo_inertia;
    Vec3 mn = Vec3::Constant(1e9), mx = Vec3::Constant(-1e9);
    for (const Vec3& p : m.v) {
      mn = mn.cwiseMin(p);
      mx = mx.cwiseMax(p);
    }
    EXPECT_LT((s.min - mn).cwiseAbs().maxCoeff(), 1e-6) << name;
    EXPECT_LT((s.max - mx).cwiseAbs().maxCoeff(), 1e-6) << name;
  }
  EXPECT_EQ(LoadShape(TempPath("box_be.ply")).format, "ply binary_big_endian");
  EXPECT_EQ(LoadShape(TempPath("box_bin.stl")).format, "stl binary");
}

/// A tetrahedron's solid against a Monte-Carlo integral of uniform points inside it (an
/// independent reference), and inward-facing faces give the same solid.
TEST(ShapeFile, TetrahedronMatchesMonteCarloAndInwardFacesAreFlipped) {
  TestMesh m;
  m.v = {Vec3(0.01, 0.02, 0.0), Vec3(0.12, 0.0, 0.01), Vec3(0.03, 0.09, 0.02), Vec3(0.04, 0.03, 0.11)};
  m.f = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  // Orient outward: the normal of each face away from the centroid.
  const Vec3 centroid = (m.v[0] + m.v[1] + m.v[2] + m.v[3]) / 4.0;
  for (auto& t : m.f) {
    const Vec3 a = m.v[static_cast<std::size_t>(t[0])], b = m.v[static_cast<std::size_t>(t[1])],
               c = m.v[static_cast<std::size_t>(t[2])];
    if ((b - a).cross(c - a).dot(a - centroid) < 0) std::swap(t[1], t[2]);
  }
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Mat4 mc = Mat4::Zero();
  const int n = 400000;
  for (int i = 0; i < n; ++i) {
    double a = u(rng), b = u(rng), c = u(rng);  // uniform in the simplex by folding the cube
    if (a + b > 1) { a = 1 - a; b = 1 - b; }
    if (b + c > 1) { const double t = c; c = 1 - a - b; b = 1 - t; }
    else if (a + b + c > 1) { const double t = c; c = a + b + c - 1; a = 1 - b - t; }
    const Vec3 x = m.v[0] + a * (m.v[1] - m.v[0]) + b * (m.v[2] - m.v[0]) + c * (m.v[3] - m.v[0]);
    Eigen::Vector4d h(x.x(), x.y(), x.z(), 1.0);
    mc += h * h.transpose() / n;
  }
  const ShapeSolid s = LoadShape(WriteShape("tet.obj", Obj(m)));
  ASSERT_TRUE(s.closed_mesh) << s.solid;
  EXPECT_NEAR(s.volume, std::abs((m.v[1] - m.v[0]).dot((m.v[2] - m.v[0]).cross(m.v[3] - m.v[0]))) / 6.0, 1e-15);
  EXPECT_LT((s.unit_pseudo_inertia - mc).cwiseAbs().maxCoeff(), 2e-4 * mc.cwiseAbs().maxCoeff()) << s.unit_pseudo_inertia
                                                                                                   << "\n" << mc;
  TestMesh inward = m;
  for (auto& t : inward.f) std::swap(t[1], t[2]);
  const ShapeSolid si = LoadShape(WriteShape("tet_inward.obj", Obj(inward)));
  EXPECT_TRUE(si.closed_mesh);
  EXPECT_LT((si.unit_pseudo_inertia - s.unit_pseudo_inertia).cwiseAbs().maxCoeff(), 1e-15);
}

/// Point clouds, open meshes and inconsistently oriented meshes fall back to the bounding box's
/// solid, and say so.
TEST(ShapeFile, NonClosedShapesUseTheirBoundingBox) {
  const Vec3 lo(-0.03, -0.02, 0.0), hi(0.1, 0.02, 0.04);
  TestMesh m = BoxMesh(lo, hi);
  const Mat4 box = BoxJ(lo, hi);
  TestMesh cloud = m;
  cloud.f.clear();
  const ShapeSolid c = LoadShape(WriteShape("cloud.ply", PlyAscii(cloud)));
  EXPECT_FALSE(c.closed_mesh);
  EXPECT_EQ(c.solid, "bounding box (a point cloud)");
  EXPECT_LT((c.unit_pseudo_inertia - box).cwiseAbs().maxCoeff(), 1e-15);
  TestMesh open = m;
  open.f.pop_back();
  const ShapeSolid o = LoadShape(WriteShape("open.obj", Obj(open)));
  EXPECT_FALSE(o.closed_mesh);
  EXPECT_NE(o.solid.find("open mesh: 3 boundary"), std::string::npos) << o.solid;
  TestMesh flipped = m;
  std::swap(flipped.f[0][1], flipped.f[0][2]);
  std::swap(flipped.f[1][1], flipped.f[1][2]);
  const ShapeSolid f = LoadShape(WriteShape("flipped.stl", StlAscii(flipped)));
  EXPECT_FALSE(f.closed_mesh);
  EXPECT_NE(f.solid.find("bounding box"), std::string::npos) << f.solid;
  EXPECT_LT((f.unit_pseudo_inertia - box).cwiseAbs().maxCoeff(), 1e-15);
}

/// Errors that concern the whole file.
TEST(ShapeFile, WholeFileErrorsNameTheFile) {
  const TestMesh m = BoxMesh(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1));
  EXPECT_NE(ErrorOfShapeFile(TempPath("missing.obj")).find("cannot open shape file"), std::string::npos);
  EXPECT_NE(ErrorOfShapeFile(WriteShape("box.off", Obj(m))).find("unknown shape format '.off'"), std::string::npos);
  EXPECT_NE(ErrorOfShapeFile(WriteShape("three.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")).find("has 3 points"),
            std::string::npos);
  EXPECT_NE(ErrorOfShapeFile(WriteShape("flat.obj", "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0.1 0.1 0\n"))
                .find("no extent along z"),
            std::string::npos);
  const std::string mm = ErrorOfShapeFile(WriteShape("mm.obj", Obj(BoxMesh(Vec3(0, 0, 0), Vec3(100, 30, 30)))));
  EXPECT_NE(mm.find("100 m across"), std::string::npos) << mm;
  EXPECT_NE(mm.find("millimetres"), std::string::npos) << mm;
}

struct CaseShapeFile {
  const char* name;
  std::string bytes;
  const char* expected;  // "FILE:LINE: field 'F'" without the path, and the reason
};

void ExpectErrors(const std::vector<CaseShapeFile>& cases) {
  for (const CaseShapeFile& c : cases) {
    const std::string path = WriteShape(c.name, c.bytes);
    const std::string e = ErrorOfShapeFile(path);
    EXPECT_EQ(e.rfind(path + ":", 0), 0u) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.name << ": expected '" << c.expected << "' in\n" << e;
  }
}

const char* kObjVerts = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\n";

/// OBJ: one error per malformed field, each naming its line and field.
TEST(ShapeFile, ObjNamesEveryMalformedField) {
  const std::string v = kObjVerts;
  ExpectErrors({
      {"vx.obj", v + "v x 0 0\n", ":5: field 'v.x': not a number: 'x'"},
      {"vy.obj", v + "v 0 1e999 0\n", ":5: field 'v.y': not a finite number"},
      {"vz.obj", v + "v 0 0 0.1m\n", ":5: field 'v.z': not a number"},
      {"vcount.obj", v + "v 0 0\n", ":5: field 'v': expected 'v x y z'"},
      {"vw.obj", v + "v 0 0 0 0\n", ":5: field 'v.w': must be positive"},
      {"vcolor.obj", v + "v 0 0 0 1 red 0\n", ":5: field 'v.color': not a number"},
      {"fshort.obj", v + "f 1 2\n", ":5: field 'f': a face needs at least 3 vertices"},
      {"fnan.obj", v + "f 1 two 3\n", ":5: field 'f[2]': not an integer: 'two'"},
      {"fzero.obj", v + "f 0 2 3\n", ":5: field 'f[1]': vertex index 0 out of range (the file has 4 vertices"},
      {"fbig.obj", v + "f 1 2 5\n", ":5: field 'f[3]': vertex index 5 out of range"},
      {"fneg.obj", v + "f -1 -2 -5\n", ":5: field 'f[3]': vertex index -5 out of range"},
  });
  // Negative indices count from the last vertex.
  EXPECT_NO_THROW(LoadShape(WriteShape("fneg_ok.obj", v + "f -4 -3 -2\nf -4 -2 -1\nf -4 -1 -3\nf -3 -1 -2\n")));
}

const char* kPlyHead = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                       "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
const char* kPlyVerts = "0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n";

/// PLY (ascii header and body; binary body): one error per malformed field.
TEST(ShapeFile, PlyNamesEveryMalformedField) {
  const std::string h = kPlyHead, v = kPlyVerts;
  const std::string tail = "element vertex 4\nproperty float x\nproperty float y\nproperty float z\nend_header\n" + v;
  ExpectErrors({
      {"magic.ply", "plx\n" + tail, ":1: field 'magic': expected 'ply'"},
      {"format.ply", "ply\nformat text 1.0\n" + tail, ":2: field 'format': expected 'format ascii|"},
      {"version.ply", "ply\nformat ascii 2.0\n" + tail, ":2: field 'format': version '2.0'"},
      {"noformat.ply", "ply\n" + tail, "field 'format': missing"},
      {"count.ply", "ply\nformat ascii 1.0\nelement vertex four\n", ":3: field 'element vertex': not an integer"},
      {"negcount.ply", "ply\nformat ascii 1.0\nelement vertex -4\n", ":3: field 'element vertex': negative count"},
      {"element.ply", "ply\nformat ascii 1.0\nelement vertex\n", ":3: field 'element': expected 'element NAME COUNT'"},
      {"ptype.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float128 x\n",
       ":4: field 'property x': unknown type 'float128'"},
      {"ltype.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\n",
       ":4: field 'property vertex_indices': list count type 'float'"},
      {"litype.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar integer vertex_indices\n",
       ":4: field 'property vertex_indices': unknown type 'integer'"},
      {"pform.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float\n", ":4: field 'property': expected"},
      {"porphan.ply", "ply\nformat ascii 1.0\nproperty float x\n", ":3: field 'property': before any 'element'"},
      {"keyword.ply", "ply\nformat ascii 1.0\nvertices 4\n", ":3: field 'vertices': unknown header keyword"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 4\n", "field 'end_header': missing"},
      {"novertex.ply", "ply\nformat ascii 1.0\nelement face 0\nproperty list uchar int vertex_indices\nend_header\n",
       "field 'element vertex': missing from the header"},
      {"noz.ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nend_header\n",
       ":3: field 'vertex.z': no such property"},
      {"vy.ply", h + "0 0 0\n0.1 oops 0\n0 0.1 0\n0 0 0.1\n3 0 1 2\n", ":11: field 'vertex.y': not a number: 'oops'"},
      {"vfew.ply", h + "0 0 0\n0.1 0\n0 0.1 0\n0 0 0.1\n3 0 1 2\n", ":11: field 'vertex.z': missing"},
      {"vmany.ply", h + "0 0 0\n0.1 0 0 7\n0 0.1 0\n0 0 0.1\n3 0 1 2\n", ":11: field 'vertex': expected 3 values"},
      {"trunc.ply", h + "0 0 0\n0.1 0 0\n", "field 'vertex': truncated: 2 of 4 vertex lines"},
      {"lcount.ply", h + v + "x 0 1 2\n", ":14: field 'face.vertex_indices.count': not an integer"},
      {"llen.ply", h + v + "4 0 1 2\n", ":14: field 'face.vertex_indices': the list says 4 values"},
      {"lidx.ply", h + v + "3 0 1 2.5\n", ":14: field 'face.vertex_indices[2]': not an integer"},
      {"lrange.ply", h + v + "3 0 1 4\n", ":14: field 'face[0].vertex_indices[2]': vertex index 4 out of range (0..3)"},
      {"lshort.ply", h + v + "2 0 1\n", ":14: field 'face[0].vertex_indices': a face needs at least 3 vertices"},
  });
  // Binary: the record's index and property, and the byte offset.
  TestMesh m = BoxMesh(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1));
  const std::string bin = PlyBinary(m, false);
  const std::size_t body = bin.find("end_header\n") + 11;
  std::string nan = bin;
  const double q = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(nan.data() + body + 2 * 25 + 8, &q, 8);  // vertex 2's y (25 bytes per vertex)
  std::string range = bin;
  const std::uint32_t big = 99;
  std::memcpy(range.data() + body + 8 * 25 + 1 + 4, &big, 4);  // face 0's second index
  ExpectErrors({
      {"bin_trunc.ply", bin.substr(0, bin.size() - 3), "field 'face[11].vertex_indices': truncated"},
      {"bin_trail.ply", bin + "xx", "2 bytes after the last element"},
      {"bin_nan.ply", nan, "field 'vertex[2].y': not finite"},
      {"bin_range.ply", range, "field 'face[0].vertex_indices[1]': vertex index 99 out of range (0..7)"},
  });
}

/// STL ascii and binary: one error per malformed field.
TEST(ShapeFile, StlNamesEveryMalformedField) {
  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0.1 0\nendloop\nendfacet\n";
  const std::string ok = "solid t\n" + facet + "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.1 0 0\nvertex 0 0 0.1\nendloop\nendfacet\n";
  ExpectErrors({
      {"nosolid.stl", "solidx\n" + facet, ":1: field 'solidx': expected 'solid NAME' first"},
      {"normal.stl", "solid t\nfacet normal 0 zero 1\n", ":2: field 'facet normal.y': not a number: 'zero'"},
      {"normalform.stl", "solid t\nfacet 0 0 1\n", ":2: field 'facet': expected 'facet normal nx ny nz'"},
      {"vx.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex a 0 0\n", ":4: field 'vertex.x': not a number"},
      {"vz.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 inf\n", ":4: field 'vertex.z': not a finite"},
      {"vcount.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0\n", ":4: field 'vertex': expected 'vertex x y z'"},
      {"loop.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\n",
       ":3: field 'outer loop': a facet needs 3 vertices, got 2"},
      {"keyword.stl", "solid t\nfacet normal 0 0 1\nouter loop\nvertx 0 0 0\n", ":4: field 'vertx': unknown keyword"},
      {"nested.stl", "solid t\nsolid u\n", ":2: field 'solid': 'solid' inside a solid"},
      {"noend.stl", ok, "field 'endsolid': missing"},
  });
  TestMesh m = BoxMesh(Vec3(0, 0, 0), Vec3(0.1, 0.1, 0.1));
  const std::string bin = StlBinary(m);
  std::string nan = bin;
  const float q = std::numeric_limits<float>::quiet_NaN();
  std::memcpy(nan.data() + 84 + 50 * 3 + 12 + 12 * 1 + 4 * 2, &q, 4);  // triangle 4, vertex 2, z
  ExpectErrors({
      {"bin_trunc.stl", bin.substr(0, bin.size() - 10), "field 'triangle count': the header says 12 triangles"},
      {"bin_short.stl", bin.substr(0, 60), "field 'triangle count': binary STL shorter than its 84-byte header"},
      {"bin_nan.stl", nan, "field 'vertex.z': triangle 4, vertex 2"},
  });
}

}  // namespace
}  // namespace heft
