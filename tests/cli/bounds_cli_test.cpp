// heft estimate --bounds: every malformed field a usage error naming it, the bounded estimate in
// the result, and the diagnostic when the bounds exclude the centre of mass the data support.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <random>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_support.hpp"
#include "live_support.hpp"
#include "heft/sim/synthetic_log.hpp"

namespace {

/// A box-shaped payload (0.5 kg, 0.2 × 0.06 × 0.06 m centred at (0.05, 0, 0.02)) along the default
/// smooth motion, with the default noise on wrench, specific force, gyro and angular acceleration.
std::string BoxLog() {
  static const std::string path = [] {
    const std::string p = Tmp("bounds_box.csv");
    const double m = 0.5;
    const heft::Vec3 h(0.1, 0.03, 0.03);
    const heft::Vec3 s = h.array().square();
    heft::RigidPayload payload{m, heft::Vec3(0.05, 0.0, 0.02),
                               (m / 3.0 * heft::Vec3(s.y() + s.z(), s.x() + s.z(), s.x() + s.y())).asDiagonal()};
    heft::SyntheticLogOptions o;
    o.duration_s = 8.0;
    heft::WriteSyntheticLog(p, payload, o);
    return p;
  }();
  return path;
}

nlohmann::json ParseJsonFile(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

bool HasDiagnostic(const nlohmann::json& j, const std::string& code) {
  for (const auto& d : j.at("diagnostics")) {
    if (d.at("code") == code) return true;
  }
  return false;
}

TEST(BoundsCli, HelpDescribesBounds) {
  const CliRun r = Heft("estimate --help");
  EXPECT_NE(r.out.find("--bounds"), std::string::npos);
  EXPECT_NE(r.out.find("box:xmin,ymin,zmin,xmax,ymax,zmax"), std::string::npos);
  EXPECT_NE(r.out.find("ellipsoid:cx,cy,cz,ax,ay,az"), std::string::npos);
}

/// One usage error (exit 2) per malformed field, each naming the field.
TEST(BoundsCli, EveryMalformedFieldIsAUsageErrorNamingIt) {
  const std::string log = BoxLog();
  auto expect_usage = [&](const std::string& spec, const std::string& names) {
    const CliRun r = Heft("estimate " + log + " -q --bounds '" + spec + "'");
    EXPECT_EQ(r.code, 2) << spec << "\n" << r.out;
    EXPECT_NE(r.out.find("--bounds"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(names), std::string::npos) << spec << ": " << r.out;
  };
  expect_usage("sphere:0,0,0,1,1,1", "field 'kind'");
  expect_usage("box", "expected 'box:xmin");
  expect_usage("box:0,0,0,1,1", "expected 6 comma-separated fields");
  expect_usage("ellipsoid:0,0,0,1,1,1,1", "got 7");
  const std::vector<std::string> box = {"xmin", "ymin", "zmin", "xmax", "ymax", "zmax"};
  const std::vector<std::string> ell = {"cx", "cy", "cz", "ax", "ay", "az"};
  for (std::size_t i = 0; i < 6; ++i) {
    std::vector<std::string> f = {"-1", "-1", "-1", "1", "1", "1"};
    f[i] = "x1";
    const std::string fields = f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
    expect_usage("box:" + fields, "field '" + box[i] + "': not a number");
    expect_usage("ellipsoid:" + fields, "field '" + ell[i] + "': not a number");
    f[i] = "";
    const std::string empty = f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
    expect_usage("box:" + empty, "field '" + box[i] + "': empty");
    f[i] = "inf";
    const std::string inf = f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5];
    expect_usage("ellipsoid:" + inf, "field '" + ell[i] + "': not a finite number");
  }
  for (std::size_t i = 0; i < 3; ++i) {
    std::vector<std::string> f = {"-1", "-1", "-1", "1", "1", "1"};
    f[i + 3] = "-2";
    expect_usage("box:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5],
                 "field '" + box[i + 3] + "': must exceed " + box[i]);
    f = {"0", "0", "0", "1", "1", "1"};
    f[i + 3] = "0";
    expect_usage("ellipsoid:" + f[0] + "," + f[1] + "," + f[2] + "," + f[3] + "," + f[4] + "," + f[5],
                 "field '" + ell[i + 3] + "': semi-axis must be positive");
  }
}

/// Bounds that contain the payload: the estimate is consistent, inside them, with a positive
/// margin, and no bounds diagnostic fires.
TEST(BoundsCli, BoundsThatContainThePayloadGiveAnEstimateInsideThem) {
  const std::string log = BoxLog();
  for (const std::string& spec : {std::string("box:-0.06,-0.035,-0.015,0.16,0.035,0.055"),
                                  std::string("ellipsoid:0.05,0,0.02,0.19,0.06,0.06")}) {
    const std::string json = Tmp("bounds_inside.json");
    const CliRun r = Heft("estimate " + log + " --bounds " + spec + " -o " + json);
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_NE(r.out.find("inside --bounds"), std::string::npos) << r.out;
    const nlohmann::json j = ParseJsonFile(json);
    const auto& c = j.at("consistency");
    EXPECT_EQ(c.at("bounds").get<std::string>().substr(0, spec.find(':')), spec.substr(0, spec.find(':')));
    EXPECT_GT(c.at("margin").get<double>(), 0.0);
    EXPECT_GT(c.at("bounds_margin").get<double>(), 0.0);
    EXPECT_TRUE(j.at("physically_consistent").get<bool>());
    EXPECT_FALSE(HasDiagnostic(j, "bounds_exclude_com")) << j.at("diagnostics").dump();
    EXPECT_NEAR(j.at("mass").get<double>(), 0.5, 0.01);
  }
  // With the offsets (16 parameters) too.
  const std::string json = Tmp("bounds_bias.json");
  const CliRun r = Heft("estimate " + log + " -q --bias --bounds box:-0.06,-0.035,-0.015,0.16,0.035,0.055 -o " + json);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = ParseJsonFile(json);
  EXPECT_GT(j.at("consistency").at("margin").get<double>(), 0.0);
  EXPECT_TRUE(j.at("physically_consistent").get<bool>());
  EXPECT_NEAR(j.at("mass").get<double>(), 0.5, 0.02);
}

/// A box that excludes the centre of mass the data support (x from 0.1 m; the payload's is at
/// 0.05 m): the diagnostic fires, naming the axis, and the reported estimate stays inside the box.
/// Without --bounds the same log raises no such diagnostic.
TEST(BoundsCli, ABoxThatExcludesTheComRaisesADiagnostic) {
  const std::string log = BoxLog();
  const std::string json = Tmp("bounds_exclude.json");
  const CliRun r = Heft("estimate " + log + " --bounds box:0.1,-0.035,-0.015,0.3,0.035,0.055 -o " + json);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = ParseJsonFile(json);
  ASSERT_TRUE(HasDiagnostic(j, "bounds_exclude_com")) << j.at("diagnostics").dump();
  for (const auto& d : j.at("diagnostics")) {
    if (d.at("code") != "bounds_exclude_com") continue;
    EXPECT_EQ(d.at("severity"), "warning");
    EXPECT_NE(d.at("message").get<std::string>().find("along x"), std::string::npos) << d.dump();
  }
  EXPECT_GE(j.at("com").at(0).get<double>(), 0.1);
  EXPECT_EQ(Heft("estimate " + log + " -q --bounds box:0.1,-0.035,-0.015,0.3,0.035,0.055 --fail-on warning").code, 3);
  const std::string plain = Tmp("bounds_none.json");
  ASSERT_EQ(Heft("estimate " + log + " -q -o " + plain).code, 0);
  const nlohmann::json p = ParseJsonFile(plain);
  EXPECT_FALSE(HasDiagnostic(p, "bounds_exclude_com"));
  EXPECT_FALSE(p.at("consistency").contains("bounds"));
}

/// The recursive methods and heft live report the bounded estimate too: rls through heft estimate,
/// and every heft live line (its final one inside the bounds, with a positive margin).
TEST(BoundsCli, RlsAndLiveReportTheBoundedEstimate) {
  const std::string log = BoxLog();
  const std::string spec = "box:-0.06,-0.035,-0.015,0.16,0.035,0.055";
  const std::string json = Tmp("bounds_rls.json");
  ASSERT_EQ(Heft("estimate " + log + " -q --method rls --bounds " + spec + " -o " + json).code, 0);
  const nlohmann::json r = ParseJsonFile(json);
  EXPECT_TRUE(r.at("consistency").contains("bounds"));
  EXPECT_GT(r.at("consistency").at("margin").get<double>(), 0.0);

  const std::string out = Tmp("bounds_live.jsonl"), err = Tmp("bounds_live.err");
  heft_cli_test::LiveProcess live({"--report-every", "2", "--bounds", spec, "-o", out}, out + ".stdout", err);
  ASSERT_TRUE(live.Write(heft_cli_test::ReadFile(log)));
  live.CloseInput();
  EXPECT_EQ(live.Wait(), 0) << heft_cli_test::ReadFile(err);
  const std::vector<heft_cli_test::Json> lines = heft_cli_test::ReadLines(out);
  ASSERT_GE(lines.size(), 2u);
  for (const auto& line : lines) {
    if (!line.contains("consistency")) continue;
    EXPECT_EQ(line["consistency"]["bounds"].get<std::string>().rfind("box:", 0), 0u) << line.dump().substr(0, 300);
  }
  EXPECT_EQ(lines.back()["type"], "final");
  EXPECT_GT(lines.back()["consistency"]["margin"].get<double>(), 0.0);
  EXPECT_NEAR(lines.back()["mass"].get<double>(), 0.5, 0.01);
}

/// Static poses with --bounds: mass and centre of mass from the poses, the undetermined inertia
/// held strictly inside the box (the barrier's centre along the directions the poses leave free).
TEST(BoundsCli, StaticPosesWithBoundsStayInside) {
  const std::string path = Tmp("bounds_static.csv");
  {
    std::ofstream f(path);
    f << "t,fx,fy,fz,tx,ty,tz,sx,sy,sz,wx,wy,wz\n";
    const double m = 1.2;
    const heft::Vec3 c(0.01, -0.02, 0.05);
    const heft::Vec3 dirs[6] = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {0, -0.6, -0.8}, {-0.8, 0.6, 0}, {0.6, 0, -0.8}};
    std::mt19937_64 rng(4);
    std::normal_distribution<double> n;
    double t = 0.0;
    for (const heft::Vec3& u : dirs) {
      const heft::Vec3 sf = 9.81 * u.normalized();
      for (int k = 0; k < 20; ++k, t += 0.01) {
        const heft::Vec3 force = m * sf + 0.05 * heft::Vec3(n(rng), n(rng), n(rng));
        const heft::Vec3 torque = (m * c).cross(sf) + 0.0025 * heft::Vec3(n(rng), n(rng), n(rng));
        char row[512];
        std::snprintf(row, sizeof row, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0,0,0\n", t,
                      force.x(), force.y(), force.z(), torque.x(), torque.y(), torque.z(), sf.x(), sf.y(), sf.z());
        f << row;
      }
      t += 1.0;
    }
  }
  const std::string json = Tmp("bounds_static.json");
  const CliRun r = Heft("estimate " + path + " -q --bounds box:-0.05,-0.06,0,0.07,0.02,0.1 -o " + json);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = ParseJsonFile(json);
  EXPECT_FALSE(j.at("static_poses").is_null());
  EXPECT_TRUE(j.at("consistency").contains("bounds"));
  EXPECT_GT(j.at("consistency").at("margin").get<double>(), 0.0);
  EXPECT_GT(j.at("consistency").at("bounds_margin").get<double>(), 0.0);
  EXPECT_NEAR(j.at("mass").get<double>(), 1.2, 0.01);
  EXPECT_NEAR(j.at("com").at(2).get<double>(), 0.05, 0.003);
  EXPECT_FALSE(HasDiagnostic(j, "bounds_exclude_com")) << j.at("diagnostics").dump();
}

}  // namespace

namespace {

/// The box payload's solid as a closed OBJ mesh (0.2 × 0.06 × 0.06 m centred at (0.05, 0, 0.02)),
/// padded by `pad` m on every side.
std::string BoxObj(const std::string& name, double pad) {
  const std::string path = Tmp(name);
  std::ofstream f(path);
  const heft::Vec3 lo = heft::Vec3(-0.05, -0.03, -0.01) - heft::Vec3::Constant(pad);
  const heft::Vec3 hi = heft::Vec3(0.15, 0.03, 0.05) + heft::Vec3::Constant(pad);
  for (int i = 0; i < 8; ++i) {
    f << "v " << ((i & 4) ? hi.x() : lo.x()) << " " << ((i & 2) ? hi.y() : lo.y()) << " " << ((i & 1) ? hi.z() : lo.z())
      << "\n";
  }
  f << "f 1 2 4 3\nf 5 7 8 6\nf 1 5 6 2\nf 3 4 8 7\nf 1 3 7 5\nf 2 6 8 4\n";
  return path;
}

}  // namespace

TEST(BoundsCli, HelpDescribesShapeAndPrior) {
  const CliRun r = Heft("estimate --help");
  EXPECT_NE(r.out.find("--shape"), std::string::npos);
  EXPECT_NE(r.out.find("PLY"), std::string::npos);
  EXPECT_NE(r.out.find("--prior"), std::string::npos);
  EXPECT_NE(r.out.find("relative_std"), std::string::npos);
  EXPECT_NE(Heft("live --help").out.find("--shape"), std::string::npos);
}

/// --shape: the mesh's box becomes the bounds, its solid the nominal of an evidence-weighted prior;
/// the estimate is inside, the result says so, and the summary names the prior.
TEST(BoundsCli, ShapeGivesTheMapEstimateInsideItsBox) {
  const std::string log = BoxLog();
  const std::string json = Tmp("shape.json");
  const CliRun r = Heft("estimate " + log + " --shape " + BoxObj("shape.obj", 0.0) + " -o " + json);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("MAP estimate with the shape"), std::string::npos) << r.out;
  const nlohmann::json j = ParseJsonFile(json);
  const auto& c = j.at("consistency");
  EXPECT_EQ(c.at("bounds").get<std::string>().rfind("box:-0.05,-0.03,-0.01,0.15,0.03,0.05", 0), 0u) << c.dump();
  const auto& prior = c.at("prior");
  EXPECT_NE(prior.at("source").get<std::string>().find("(closed mesh)"), std::string::npos) << prior.dump();
  EXPECT_EQ(prior.at("weight_rule"), "evidence");
  EXPECT_GT(prior.at("weight").get<double>(), 0.0);
  EXPECT_TRUE(std::isfinite(prior.at("log_evidence").get<double>()));
  EXPECT_TRUE(c.at("projected").get<bool>());
  EXPECT_GT(c.at("margin").get<double>(), 0.0);
  EXPECT_GT(c.at("bounds_margin").get<double>(), 0.0);
  EXPECT_TRUE(j.at("physically_consistent").get<bool>());
  EXPECT_NE(j.at("std").at("source").get<std::string>().find("Laplace posterior"), std::string::npos);
  EXPECT_NEAR(j.at("mass").get<double>(), 0.5, 0.01);
  // The payload is that box: the estimate's inertia lies closer to it than the default's.
  const std::string plain = Tmp("shape_plain.json");
  ASSERT_EQ(Heft("estimate " + log + " -q -o " + plain).code, 0);
  const nlohmann::json p = ParseJsonFile(plain);
  const double truth[3] = {0.5 / 3 * (0.0009 + 0.0009), 0.5 / 3 * (0.01 + 0.0009), 0.5 / 3 * (0.01 + 0.0009)};
  double e_shape = 0, e_plain = 0;
  for (int i = 0; i < 3; ++i) {
    e_shape += std::abs(j.at("inertia_com").at(i).at(i).get<double>() - truth[i]);
    e_plain += std::abs(p.at("inertia_com").at(i).at(i).get<double>() - truth[i]);
  }
  EXPECT_LT(e_shape, e_plain);
  // A point cloud (PLY, no faces): its bounding box's solid.
  const std::string ply = Tmp("shape_cloud.ply");
  {
    std::ofstream f(ply);
    f << "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    for (int i = 0; i < 8; ++i) f << ((i & 4) ? 0.15 : -0.05) << " " << ((i & 2) ? 0.03 : -0.03) << " " << ((i & 1) ? 0.05 : -0.01) << "\n";
  }
  const std::string cj = Tmp("shape_cloud.json");
  ASSERT_EQ(Heft("estimate " + log + " -q --shape " + ply + " -o " + cj).code, 0);
  EXPECT_NE(ParseJsonFile(cj).at("consistency").at("prior").at("source").get<std::string>().find("a point cloud"),
            std::string::npos);
}

/// --prior with relative_std: the stated weight 1/relative_std²; with --bounds too.
TEST(BoundsCli, PriorFileGivesTheMapEstimateWithItsStatedWeight) {
  const std::string log = BoxLog();
  const std::string prior = Tmp("prior.json");
  std::ofstream(prior) << "{\n  \"mass\": 0.5,\n  \"com\": [0.05, 0, 0.02],\n  \"inertia_com\": [0.0003, 0, 0, "
                          "0.0018166667, 0, 0.0018166667],\n  \"relative_std\": 0.1\n}\n";
  const std::string json = Tmp("prior_out.json");
  const CliRun r = Heft("estimate " + log + " --prior " + prior + " --bounds box:-0.06,-0.035,-0.015,0.16,0.035,0.055 -o " + json);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = ParseJsonFile(json);
  const auto& p = j.at("consistency").at("prior");
  EXPECT_NEAR(p.at("weight").get<double>(), 100.0, 1e-9);
  EXPECT_EQ(p.at("weight_rule"), "relative_std 0.1");
  EXPECT_TRUE(p.at("log_evidence").is_null());
  EXPECT_TRUE(j.at("consistency").contains("bounds"));
  EXPECT_GT(j.at("consistency").at("margin").get<double>(), 0.0);
  EXPECT_NEAR(j.at("mass").get<double>(), 0.5, 0.01);
}

/// Bad shape and prior files: exit 1, naming file, line and field; --shape with --bounds or --prior
/// is a usage error (the shape gives both).
TEST(BoundsCli, BadShapeAndPriorFilesNameFileLineAndField) {
  const std::string log = BoxLog();
  const std::string obj = Tmp("bad_shape.obj");
  std::ofstream(obj) << "v 0 0 0\nv 0.1 0 0\nv 0 0.1 zero\nv 0 0 0.1\nf 1 2 3\n";
  CliRun r = Heft("estimate " + log + " -q --shape " + obj);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(obj + ":3: field 'v.z': not a number: 'zero'"), std::string::npos) << r.out;
  const std::string prior = Tmp("bad_prior.json");
  std::ofstream(prior) << "{\n  \"mass\": 0.5,\n  \"com\": [0.05, 0],\n  \"inertia_com\": [1e-3, 0, 0, 1e-3, 0, 1e-3],\n"
                          "  \"relative_std\": 0.1\n}\n";
  r = Heft("estimate " + log + " -q --prior " + prior);
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find(prior + ":3: field 'com': expected an array of 3 numbers"), std::string::npos) << r.out;
  const std::string shape = BoxObj("shape_usage.obj", 0.0);
  EXPECT_EQ(Heft("estimate " + log + " -q --shape " + shape + " --bounds box:0,0,0,1,1,1").code, 2);
  EXPECT_EQ(Heft("estimate " + log + " -q --shape " + shape + " --prior " + prior).code, 2);
  EXPECT_EQ(Heft("estimate " + log + " -q --shape " + Tmp("no_such.stl")).code, 2);
}

/// heft live --shape: every report carries the prior, the final one strictly inside.
TEST(BoundsCli, LiveReportsTheShapePrior) {
  const std::string log = BoxLog();
  const std::string out = Tmp("shape_live.jsonl"), err = Tmp("shape_live.err");
  heft_cli_test::LiveProcess live({"--report-every", "2", "--shape", BoxObj("shape_live.obj", 0.0), "-o", out},
                                  out + ".stdout", err);
  ASSERT_TRUE(live.Write(heft_cli_test::ReadFile(log)));
  live.CloseInput();
  EXPECT_EQ(live.Wait(), 0) << heft_cli_test::ReadFile(err);
  const std::vector<heft_cli_test::Json> lines = heft_cli_test::ReadLines(out);
  ASSERT_GE(lines.size(), 2u);
  for (const auto& line : lines) {
    if (!line.contains("consistency")) continue;
    EXPECT_EQ(line["consistency"]["prior"]["weight_rule"], "evidence") << line.dump().substr(0, 300);
  }
  EXPECT_EQ(lines.back()["type"], "final");
  EXPECT_GT(lines.back()["consistency"]["margin"].get<double>(), 0.0);
  EXPECT_NEAR(lines.back()["mass"].get<double>(), 0.5, 0.01);
}
