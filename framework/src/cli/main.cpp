// The spinvar command: plugins, describe, modal, check, run (one source each in this folder).
#include <cstdlib>  // defines __GLIBC__ on glibc
#include <iostream>
#include <string>
#include <vector>

#include "cli/command.hpp"
#include "spinvar/common/errors.hpp"
#include "spinvar/model/model.hpp"
#ifdef __GLIBC__
#include <malloc.h>  // mallopt
#endif

using namespace spinvar;

namespace {

constexpr const char* kUsage =
    "usage: spinvar <command> [options]\n"
    "\n"
    "commands:\n"
    "  plugins                 list the model plugins on the plugin path\n"
    "  describe PLUGIN         parameters, units and design variables of a plugin\n"
    "  modal PLUGIN --speed W  equilibrium, eigenvalues, frequencies and sensitivities\n"
    "  run STUDY.json          run a study: CSV, JSON and PNG plots in --out\n"
    "  check PLUGIN [--speed W] checks for plugin authors: parameters, assembly, mass matrix,\n"
    "                          equilibrium, sensitivities against central differences\n"
    "\n"
    "'spinvar <command> --help' describes a command, 'spinvar --version' the build. Plugins\n"
    "are searched in $SPINVAR_PLUGIN_PATH (':'-separated), then in the plugins/ folder beside\n"
    "this program.\n";

}  // namespace

int main(int argc, char** argv) {
#ifdef __GLIBC__
  // Memory a run frees (the checkpoint's hashing of the libraries, a step's buffers) stays with
  // the process, up to 64 MiB, for its next allocations instead of going back to the system and
  // faulting in again page by page: a sweep's per-point buffers are many and small.
  mallopt(M_TOP_PAD, 64 << 20);
#endif
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return 0;
  }
  if (args[0] == "--version" || args[0] == "-V") {
    // The plugin API version is what a plugin must be built against to load.
    std::cout << "spinvar " << SPINVAR_VERSION << "\nplugin API version " << kPluginApiVersion
              << "\nbuild type " << SPINVAR_BUILD_TYPE << "\n";
    return 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  try {
    if (cmd == "plugins") return cli::plugins(args);
    if (cmd == "describe") return cli::describe(args);
    if (cmd == "modal") return cli::modal(args);
    if (cmd == "run") return cli::run(args);
    if (cmd == "check") return cli::check(args);
    std::cerr << "spinvar: unknown command '" << cmd << "'\n\n" << kUsage;
    return 2;
  } catch (const cli::Usage& e) {
    std::cerr << "spinvar " << cmd << ": " << e.what() << " (see 'spinvar " << cmd << " --help')\n";
    return 2;
  } catch (const InputError& e) {
    std::cerr << "spinvar: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "spinvar: error: " << e.what() << "\n";
    return 1;
  }
}
