// LoadPayloadPrior (--prior) and ShapePrior (--shape): the weight each confidence gives, and one
// error per malformed field of a prior file, each naming file, line and field.
#include "heft/pipeline/payload_prior.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "heft/estimation/consistent_estimation.hpp"
#include "heft/inertia/inertial_parameters.hpp"
#include "support/test_tmp.hpp"

namespace heft {
namespace {

/// A file of this test's own (tests/support/test_tmp.hpp).
using ::heft::test::TestTmpPath;

std::string Write(const std::string& name, const std::string& text) {
  const std::string p = TestTmpPath(name);
  std::ofstream(p) << text;
  return p;
}

std::string ErrorOf(const std::string& path) {
  try {
    LoadPayloadPrior(path);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

// One key per line: line 2 mass, 3 com, 4 inertia_com, 5 the confidence.
std::string Prior(const std::string& mass, const std::string& com, const std::string& inertia,
                  const std::string& confidence) {
  return "{\n  \"mass\": " + mass + ",\n  \"com\": " + com + ",\n  \"inertia_com\": " + inertia + ",\n  " + confidence +
         "\n}\n";
}
const std::string kCom = "[0.05, 0.0, 0.02]";
const std::string kInertia = "[0.0003, 0, 0, 0.0018, 0, 0.0018]";
const std::string kRel = "\"relative_std\": 0.2";

/// The covariance block text, 10×10 with covariance_order, `diag` on the diagonal.
std::string Covariance(const std::vector<std::string>& diag, const std::string& off = "0") {
  std::string s = "\"covariance_order\": [\"m\", \"mcx\", \"mcy\", \"mcz\", \"Ixx\", \"Ixy\", \"Ixz\", \"Iyy\", \"Iyz\", \"Izz\"],\n"
                  "  \"covariance\": [\n";
  for (int r = 0; r < 10; ++r) {
    s += "    [";
    for (int c = 0; c < 10; ++c) s += std::string(c ? ", " : "") + (r == c ? diag[static_cast<std::size_t>(r)] : (r == 1 && c == 0 ? off : "0"));
    s += r < 9 ? "],\n" : "]\n";
  }
  return s + "  ]";
}

TEST(PayloadPrior, RelativeStdAndCovarianceGiveTheirWeights) {
  const PseudoInertiaPrior rel = LoadPayloadPrior(Write("rel.json", Prior("0.5", kCom, kInertia, kRel)));
  EXPECT_NEAR(rel.weight, 25.0, 1e-12);
  EXPECT_EQ(rel.weight_rule, "relative_std 0.2");
  EXPECT_FALSE(rel.scale_by_mass);
  const InertialParameters nominal =
      InertialParameters::FromMassComInertia(0.5, Vec3(0.05, 0, 0.02), Vec3(0.0003, 0.0018, 0.0018).asDiagonal());
  EXPECT_LT((rel.nominal - nominal.PseudoInertia()).cwiseAbs().maxCoeff(), 1e-15);
  // A covariance s²·G₀⁻¹ (relative spread s in J₀'s metric) gives 1/s².
  const Mat4 K = nominal.PseudoInertia().inverse();
  ParamMatrix<10> G;
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) G(i, j) = (K * PseudoInertiaBasis(i) * K * PseudoInertiaBasis(j)).trace();
  }
  const ParamMatrix<10> cov = 0.3 * 0.3 * G.inverse();
  EXPECT_NEAR(PriorWeightFromCovariance(nominal.PseudoInertia(), cov), 1.0 / 0.09, 1e-6);
  std::vector<std::string> d(10, "1e-6");
  const PseudoInertiaPrior c = LoadPayloadPrior(Write("cov.json", Prior("0.5", kCom, kInertia, Covariance(d))));
  EXPECT_EQ(c.weight_rule, "covariance");
  ParamMatrix<10> diag = 1e-6 * ParamMatrix<10>::Identity();
  EXPECT_NEAR(c.weight, PriorWeightFromCovariance(nominal.PseudoInertia(), diag), 1e-9 * c.weight);
  // A result JSON's phi is a nominal too.
  const std::string phi = "{\n  \"phi\": [0.5, 0.025, 0, 0.01, 0.0006, 0, -0.0005, 0.0033, 0, 0.0031],\n  " + kRel + "\n}\n";
  EXPECT_NO_THROW(LoadPayloadPrior(Write("phi.json", phi)));
}

TEST(PayloadPrior, ShapePriorScalesItsUnitSolidByTheMass) {
  ShapeSolid s;
  s.path = "tool.stl";
  s.solid = "closed mesh";
  s.unit_pseudo_inertia = Mat4::Identity();
  s.min = Vec3(-1, -1, -1);
  s.max = Vec3(1, 2, 3);
  const PseudoInertiaPrior p = ShapePrior(s);
  EXPECT_TRUE(p.scale_by_mass);
  EXPECT_TRUE(std::isnan(p.weight));  // the evidence chooses it
  EXPECT_EQ(p.source, "shape tool.stl (closed mesh)");
  EXPECT_TRUE(ShapeBounds(s).half_extents.isApprox(Vec3(1, 1.5, 2)));
}

/// One error per malformed field, naming the file, the line of the field and the field.
TEST(PayloadPrior, EveryMalformedFieldIsNamedWithItsLine) {
  struct Case {
    const char* name;
    std::string text;
    const char* expected;
  };
  std::vector<std::string> d(10, "1e-6");
  std::vector<std::string> neg = d;
  neg[4] = "-1e-6";
  std::vector<std::string> bad = d;
  bad[7] = "\"x\"";
  std::vector<std::string> zero(10, "0");
  const std::vector<Case> cases = {
      {"json.json", "{\n  \"mass\": 0.5,\n  \"com\": [0, 0,\n}\n", "not valid JSON"},
      {"array.json", "[1, 2]\n", "expected a JSON object"},
      {"nomass.json", "{\n  \"com\": [0, 0, 0],\n  \"inertia_com\": [1, 0, 0, 1, 0, 1],\n  " + kRel + "\n}\n",
       ": field 'mass': missing"},
      {"massnum.json", Prior("\"heavy\"", kCom, kInertia, kRel), ":2: field 'mass': expected a number"},
      {"massneg.json", Prior("-0.5", kCom, kInertia, kRel), ":2: field 'mass': must be positive"},
      {"comlen.json", Prior("0.5", "[0, 0]", kInertia, kRel), ":3: field 'com': expected an array of 3 numbers"},
      {"comnum.json", Prior("0.5", "[0, null, 0]", kInertia, kRel), ":3: field 'com[1]': expected a number"},
      {"ishape.json", Prior("0.5", kCom, "[1, 2]", kRel), ":4: field 'inertia_com': expected a 3x3 nested array"},
      {"inum.json", Prior("0.5", kCom, "[0.0003, 0, 0, \"a\", 0, 0.0018]", kRel), ":4: field 'inertia_com[3]': expected a number"},
      {"irow.json", Prior("0.5", kCom, "[[1, 0, 0], [0, 1], [0, 0, 1]]", kRel), ":4: field 'inertia_com[1]': expected an array of 3"},
      {"isym.json", Prior("0.5", kCom, "[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]", kRel), ":4: field 'inertia_com': not symmetric"},
      {"iphys.json", Prior("0.5", kCom, "[0.0003, 0, 0, 0.0018, 0, 0.01]", kRel), ":4: field 'inertia_com': not physically consistent"},
      {"philen.json", "{\n  \"phi\": [0.5, 0, 0],\n  " + kRel + "\n}\n", ":2: field 'phi': expected an array of 10 numbers"},
      {"phinum.json", "{\n  \"phi\": [0.5, 0, 0, 0, \"x\", 0, 0, 1, 0, 1],\n  " + kRel + "\n}\n", ":2: field 'phi[4]': expected a number"},
      {"phiorder.json", "{\n  \"phi\": [0.5, 0, 0, 0, 1, 0, 0, 1, 0, 1],\n  \"phi_order\": [\"m\"],\n  " + kRel + "\n}\n",
       ":3: field 'phi_order': expected 10 parameter names"},
      {"relnum.json", Prior("0.5", kCom, kInertia, "\"relative_std\": \"20%\""), ":5: field 'relative_std': expected a number"},
      {"relneg.json", Prior("0.5", kCom, kInertia, "\"relative_std\": 0"), ":5: field 'relative_std': must be positive"},
      {"relbig.json", Prior("0.5", kCom, kInertia, "\"relative_std\": 1000"), ":5: field 'relative_std': must be at most 100"},
      {"none.json", "{\n  \"mass\": 0.5,\n  \"com\": [0, 0, 0],\n  \"inertia_com\": [1e-3, 0, 0, 1e-3, 0, 1e-3]\n}\n",
       ": field 'relative_std': missing: a prior needs its confidence"},
      {"both.json", Prior("0.5", kCom, kInertia, kRel + ",\n  " + Covariance(d)),
       ":5: field 'relative_std': give either relative_std or a covariance, not both"},
      {"covorder.json", Prior("0.5", kCom, kInertia, "\"covariance\": [[1]]"), ":5: field 'covariance': expected a 10x10"},
      {"covnoorder.json",
       Prior("0.5", kCom, kInertia, Covariance(d).substr(Covariance(d).find("\"covariance\""))),
       ": field 'covariance_order': missing"},
      {"covname.json", Prior("0.5", kCom, kInertia, "\"covariance_order\": [\"m\", \"mcx\", \"mcy\", \"mcz\", \"Ixx\", \"Ixy\", \"Ixz\", \"Iyy\", \"Iyz\", \"Iz\"],\n" + Covariance(d).substr(Covariance(d).find("  \"covariance\""))),
       ":5: field 'covariance_order[9]': expected \"Izz\""},
      {"covnum.json", Prior("0.5", kCom, kInertia, Covariance(bad)), ":6: field 'covariance[7][7]': expected a number"},
      {"covneg.json", Prior("0.5", kCom, kInertia, Covariance(neg)), ":6: field 'covariance[4][4]': negative variance"},
      {"covsym.json", Prior("0.5", kCom, kInertia, Covariance(d, "1e-7")), ":6: field 'covariance[1][0]': not symmetric"},
      {"covzero.json", Prior("0.5", kCom, kInertia, Covariance(zero)), ":6: field 'covariance': zero: no spread"},
  };
  for (const Case& c : cases) {
    const std::string path = Write(c.name, c.text);
    const std::string e = ErrorOf(path);
    EXPECT_EQ(e.rfind(path + ":", 0), 0u) << c.name << ": " << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.name << ": expected '" << c.expected << "' in\n" << e;
  }
  // Not positive semidefinite: a correlation beyond 1.
  std::vector<std::string> small(10, "1e-6");
  const std::string psd = Prior("0.5", kCom, kInertia, Covariance(small, "2e-6"));
  std::string sym = psd;
  const std::size_t row0 = sym.find("    [1e-6, 0");
  sym.replace(row0, 12, "    [1e-6, 2e-6");
  const std::string path = Write("covpsd.json", sym);
  const std::string e = ErrorOf(path);
  EXPECT_NE(e.find(":6: field 'covariance': not positive semidefinite"), std::string::npos) << e;
  EXPECT_NE(ErrorOf(TestTmpPath("absent.json")).find("cannot open"), std::string::npos);
}

}  // namespace
}  // namespace heft
