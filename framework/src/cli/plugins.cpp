// spinvar plugins: the model plugins on the plugin path.
#include <iostream>

#include "cli/command.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar::cli {

int plugins(const std::vector<std::string>& args) {
  po::options_description opts("spinvar plugins: list the model plugins on the plugin path");
  opts.add_options()("help,h", "show this help");
  if (!parse_command(args, opts, nullptr)) return 0;  // --help
  const PluginRegistry reg;
  const auto entries = reg.list();
  if (entries.empty()) std::cout << "no plugins found (searched the plugin path)\n";
  int status = 0;
  for (const auto& e : entries) {
    try {
      const auto p = reg.load_file(e.file);
      std::cout << std::left << std::setw(20) << e.name << p->description() << "\n"
                << std::setw(20) << "" << e.file.string() << "\n";
      // Studies and commands find a plugin by its file name, and then refuse one whose name()
      // says otherwise: say so here, where the author looks first.
      if (p->name() != e.name) {
        std::cerr << "spinvar: error: " << e.file.string() << ": the plugin file is named '"
                  << e.name << "' but the plugin calls itself '" << p->name()
                  << "'; rename one of them\n";
        status = 1;
      }
    } catch (const std::exception& ex) {
      // One broken file must not hide the others.
      std::cerr << "spinvar: error: " << ex.what() << "\n";
      status = 1;
    }
  }
  return status;
}

}  // namespace spinvar::cli
