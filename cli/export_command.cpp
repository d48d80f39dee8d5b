// heft export: a result JSON or payload JSON in the order and frame another tool documents (URDF,
// MuJoCo, Pinocchio, URScript, libfranka / Desk, YAML); docs/export.md.
#include <cstdio>
#include <exception>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.hpp"
#include "heft/io/export.hpp"
#include "heft/io/model_export.hpp"
#include "heft/io/output_file.hpp"
#include "heft/io/result_json.hpp"

namespace heft::cli {

namespace {

struct ExportArgs {
  std::string input;
  std::string to;
  std::string frame_pose;
  std::string output;
  std::string name = "payload";
  std::string parent;
  std::string into;
};

/// A model file's text, refused beyond 64 MiB (a model is kilobytes; this bounds a wrong path).
std::string ReadModelFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open (--into)");
  constexpr std::size_t kMax = std::size_t{64} << 20;
  std::string text;
  char buf[65536];
  while (in.read(buf, sizeof buf) || in.gcount() > 0) {
    text.append(buf, static_cast<std::size_t>(in.gcount()));
    if (text.size() > kMax) throw std::runtime_error(path + ": larger than 64 MiB: not a model file (--into)");
  }
  if (in.bad()) throw std::runtime_error(path + ": read error (--into)");
  return text;
}

}  // namespace

Runner AddExportCommand(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = app.add_subcommand(
      "export", "Write a payload (result or payload JSON) for URDF, MuJoCo, Pinocchio, a UR or Franka robot, or YAML");
  cmd->footer(
      "Targets, each in its documented order (docs/export.md):\n"
      "  urdf       <link NAME> with <inertial> (origin xyz = COM, mass, ixx ixy ixz iyy iyz izz about the COM)\n"
      "             and <joint NAME_joint type=fixed> from --parent (default tool0)\n"
      "  mujoco     <body NAME> with <inertial pos mass quat diaginertia> (principal moments and axes)\n"
      "--into MODEL --parent P: the whole URDF (P a link) or MuJoCo model (P a body, or world) with the payload\n"
      "attached to P, loaded back by urdfdom (URDF) before it is written.\n"
      "  pinocchio  JSON: dynamic_parameters [m, mc_x, mc_y, mc_z, Ixx, Ixy, Iyy, Ixz, Iyz, Izz], inertia about\n"
      "             the frame origin (pinocchio::Inertia::FromDynamicParameters)\n"
      "  ur         URScript: set_target_payload(m, [cx, cy, cz], [Ixx, Iyy, Izz, Ixy, Ixz, Iyz]), COM from the\n"
      "             tool flange, inertia about the COM in flange axes\n"
      "  franka     JSON: setLoad {load_mass, F_x_Cload, load_inertia (column-major)} and desk {mass,\n"
      "             centerOfMass, inertia}, COM in the flange frame, inertia about the COM\n"
      "  yaml       mass, com, inertia_com, inertia_origin, the frame, std when known\n"
      "heft's payload is in the sensor frame S. --frame-pose gives the pose of S in the target's frame T\n"
      "(flange, tool or link frame): x,y,z in m, roll,pitch,yaw in rad (R = Rz(yaw)·Ry(pitch)·Rx(roll)); the COM\n"
      "is moved and the inertia rotated (R·I·Rᵀ). Products of inertia are the tensor's elements (Ixy = −∫xy dm).\n"
      "A result JSON whose `determined` marks a quantity false (e.g. the inertia of static poses) is exported\n"
      "with a warning on standard error naming it.\n"
      "Exit 1 for a missing or malformed input (the message names the file and the field), 2 for bad options.");
  cmd->add_option("input", args->input, "Result JSON (heft estimate -o) or payload JSON (mass, com, inertia_com)")
      ->required();
  cmd->add_option("--to", args->to, "urdf, mujoco, pinocchio, ur, franka or yaml")
      ->required()
      ->check(CLI::IsMember({"urdf", "mujoco", "pinocchio", "ur", "franka", "yaml"}));
  cmd->add_option("--frame-pose", args->frame_pose,
                  "Pose of the sensor frame in the target frame: x,y,z,roll,pitch,yaw (m, rad; default identity)");
  cmd->add_option("--name", args->name, "urdf, mujoco: the payload's link / body name (the joint is NAME_joint)")
      ->capture_default_str();
  cmd->add_option("--parent", args->parent,
                  "urdf: the parent link of the fixed joint (default tool0); with --into, the link (URDF) or body (MuJoCo, "
                  "or world) to attach the payload to (required)");
  cmd->add_option("--into", args->into,
                  "urdf, mujoco: a whole model file to attach the payload to (written to -o or standard output; "
                  "never changed in place)");
  cmd->add_option("-o,--output", args->output,
                  "Write here instead of standard output (atomically: a temporary beside it, renamed)");

  return [args]() -> int {
    Pose X_TS = Pose::Identity();
    ExportTarget target = ExportTarget::kYaml;
    try {
      target = ParseExportTarget(args->to);
      if (!args->frame_pose.empty()) X_TS = ParseFramePose(args->frame_pose);
    } catch (const std::invalid_argument& e) {
      std::fprintf(stderr, "heft export: error: %s\n", e.what());
      return kExitUsage;
    }
    const bool model_target = target == ExportTarget::kUrdf || target == ExportTarget::kMujoco;
    if (!model_target && (!args->into.empty() || !args->parent.empty() || args->name != "payload")) {
      std::fprintf(stderr, "heft export: error: --into, --parent and --name are for --to urdf or mujoco\n");
      return kExitUsage;
    }
    if (!args->into.empty() && args->parent.empty()) {
      std::fprintf(stderr, "heft export: error: --into needs --parent (the %s to attach the payload to)\n",
                   target == ExportTarget::kUrdf ? "link" : "body, or world,");
      return kExitUsage;
    }
    if (target == ExportTarget::kMujoco && args->into.empty() && !args->parent.empty()) {
      std::fprintf(stderr, "heft export: error: --to mujoco writes a <body> without a parent; --parent needs --into\n");
      return kExitUsage;
    }
    ModelPlacement where;
    where.name = args->name;
    if (!args->parent.empty()) where.parent = args->parent;
    try {
      std::vector<std::string> inputs = {args->input};
      if (!args->into.empty()) inputs.push_back(args->into);
      if (!args->output.empty()) RefuseInputAsOutput(args->output, inputs);
      ExportPayload payload = LoadExportPayload(args->input);
      for (const std::string& q : payload.undetermined) {
        std::fprintf(stderr,
                     "heft export: warning: %s: the %s is not determined by its log (determined.%s: false); the "
                     "exported value is the least the data allow%s, not a measurement\n",
                     args->input.c_str(), q == "com" ? "centre of mass" : q.c_str(), q.c_str(),
                     q == "inertia" ? " (about a point mass at the COM): estimate it from a moving log (heft excite) "
                                      "or take it from CAD"
                                    : "");
      }
      if (!args->frame_pose.empty()) payload = payload.Transformed(X_TS);
      std::string text;
      if (!args->into.empty()) {
        const std::string model = ReadModelFile(args->into);
        text = target == ExportTarget::kUrdf ? AttachToUrdf(model, args->into, payload, where)
                                             : AttachToMujoco(model, args->into, payload, where);
      } else if (target == ExportTarget::kUrdf) {
        text = ExportUrdfLink(payload, where);
      } else if (target == ExportTarget::kMujoco) {
        text = ExportMujocoBody(payload, where);
      } else {
        text = ExportText(payload, target);
      }
      if (args->output.empty() || args->output == "-") {
        WriteOutputFile("-", text);
      } else {
        WriteOutputFile(args->output, text, inputs);
        std::printf("heft export (%s): %s written (%s)\n", args->to.c_str(), args->output.c_str(), payload.frame.c_str());
      }
      return kExitOk;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "heft export: error: %s\n", e.what());
    }
    return kExitFailure;
  };
}

}  // namespace heft::cli
