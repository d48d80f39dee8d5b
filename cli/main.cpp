// heft: tells a robot what it is holding. A thin command line over the heft library.
#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "commands.hpp"
#include "estimation_options.hpp"
#include "heft/core/closest_name.hpp"
#include "heft/version.hpp"

namespace {

using heft::ClosestName;

std::vector<std::string> SubcommandNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) names.push_back(sub->get_name());
  return names;
}

/// Every spelling of every option of `app`: "--name" and "-n".
std::vector<std::string> OptionNames(const CLI::App& app) {
  std::vector<std::string> names;
  for (const CLI::Option* o : app.get_options()) {
    for (const std::string& l : o->get_lnames()) names.push_back("--" + l);
    for (const std::string& s : o->get_snames()) names.push_back("-" + s);
  }
  return names;
}

/// After a parse error: for each argument that looks like an option the chosen command does not
/// have, a line naming the closest option it does have.
void SuggestOptions(const CLI::App& app, int argc, char** argv) {
  const std::vector<std::string> commands = SubcommandNames(app);
  const CLI::App* command = nullptr;
  for (int i = 1; i < argc && !command; ++i) {
    if (std::find(commands.begin(), commands.end(), argv[i]) != commands.end()) command = app.get_subcommand(argv[i]);
  }
  if (!command) return;
  const std::vector<std::string> known = OptionNames(*command);
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.size() < 2 || arg[0] != '-' || arg == "--" || (arg[1] >= '0' && arg[1] <= '9') || arg[1] == '.') continue;
    arg = arg.substr(0, arg.find('='));
    if (std::find(known.begin(), known.end(), arg) != known.end()) continue;
    const std::string hint = ClosestName(arg, known);
    if (!hint.empty()) {
      std::fprintf(stderr, "heft %s: unknown option '%s'; did you mean '%s'?\n", command->get_name().c_str(), arg.c_str(),
                   hint.c_str());
    }
  }
}

}  // namespace

namespace {

/// What stdio still holds for standard output is written now: a command whose output could not be
/// written (a full disk, a closed pipe, a file-size limit) does not exit 0.
int FinishStandardOutput(int code) {
  errno = 0;
  const bool failed = std::fflush(stdout) != 0 || std::ferror(stdout) != 0;
  if (failed) {
    const int err = errno;
    std::fprintf(stderr, "heft: error: writing standard output: %s\n", err != 0 ? std::strerror(err) : "write error");
    return code == heft::cli::kExitOk ? heft::cli::kExitFailure : code;
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  // A write to a closed pipe fails with EPIPE and one beyond a file-size limit (RLIMIT_FSIZE) with
  // EFBIG, reported by the writer with exit 1, instead of killing heft by a signal mid-line
  // (docs/hardening.md, "Output files").
  std::signal(SIGPIPE, SIG_IGN);
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{
      "heft - identify the payload a robot holds (mass, centre of mass, inertia, sensor bias) from wrist\n"
      "force/torque data. Conventions: SI units; wrench = [force; torque] the sensor exerts on the payload,\n"
      "at the sensor origin, in the sensor frame; parameters m, mcx, mcy, mcz, Ixx, Ixy, Ixz, Iyy, Iyz, Izz\n"
      "with the inertia about the sensor origin. Run 'heft demo' for an example, 'heft estimate --help' for\n"
      "the log format, --version for the version. Exit codes: 0 success, 1 bad input or failed estimate,\n"
      "2 usage error."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "heft " + std::string(heft::kVersion));
  std::map<std::string, heft::cli::Runner> runners;
  runners["estimate"] = heft::cli::AddEstimateCommand(app);
  runners["demo"] = heft::cli::AddDemoCommand(app);
  runners["excite"] = heft::cli::AddExciteCommand(app);
  runners["simulate"] = heft::cli::AddSimulateCommand(app);
  runners["spring"] = heft::cli::AddSpringCommand(app);
  runners["compensate"] = heft::cli::AddCompensateCommand(app);
  runners["export"] = heft::cli::AddExportCommand(app);
  runners["join"] = heft::cli::AddJoinCommand(app);
  runners["live"] = heft::cli::AddLiveCommand(app);
  runners["report"] = heft::cli::AddReportCommand(app);
  runners["poses"] = heft::cli::AddPosesCommand(app);
  // A first word that is no command and no option: name the closest command (CLI11 alone would say
  // "A subcommand is required").
  if (argc > 1 && argv[1][0] != '-') {
    const std::vector<std::string> commands = SubcommandNames(app);
    if (std::find(commands.begin(), commands.end(), argv[1]) == commands.end()) {
      const std::string hint = ClosestName(argv[1], commands);
      std::fprintf(stderr, "heft: '%s' is not a heft command%s (heft --help lists them)\n", argv[1],
                   hint.empty() ? "" : ("; did you mean '" + hint + "'?").c_str());
      return heft::cli::kExitUsage;
    }
  }
  // `heft COMMAND --options-json` (alone; not in --help): the command's options with their defaults,
  // for the test that checks Python reaches them (python/tests/test_options.py).
  if (argc == 3 && argv[1][0] != '-' && std::string_view(argv[2]) == "--options-json") {
    std::fputs(heft::cli::OptionsJson(app.get_subcommand(argv[1])).c_str(), stdout);
    return FinishStandardOutput(heft::cli::kExitOk);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return FinishStandardOutput(app.exit(e));
  } catch (const CLI::CallForAllHelp& e) {
    return FinishStandardOutput(app.exit(e));
  } catch (const CLI::CallForVersion& e) {
    return FinishStandardOutput(app.exit(e));
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    SuggestOptions(app, argc, argv);
    return FinishStandardOutput(heft::cli::kExitUsage);
  }
  for (const CLI::App* sub : app.get_subcommands()) return FinishStandardOutput(runners.at(sub->get_name())());
  return heft::cli::kExitUsage;
}
