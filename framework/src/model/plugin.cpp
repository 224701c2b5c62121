#include "spinvar/model/plugin.hpp"

#include <boost/dll/runtime_symbol_info.hpp>
#include <boost/dll/shared_library.hpp>
#include <cstdlib>
#include <set>

#include "io/json_reader.hpp"
#include "spinvar/common/errors.hpp"

namespace spinvar {
namespace fs = std::filesystem;

namespace {
constexpr const char* kFactory = "spinvar_create_plugin";
constexpr const char* kVersion = "spinvar_plugin_api_version";

// Members are destroyed in reverse order: the plugin object before the code that defines it.
struct Loaded {
  std::shared_ptr<boost::dll::shared_library> library;
  std::shared_ptr<ModelPlugin> plugin;
};

std::string folders(const std::vector<fs::path>& search) {
  std::string s;
  for (const auto& p : search) s += (s.empty() ? "" : ", ") + p.string();
  return s.empty() ? "(none)" : s;
}
}  // namespace

std::vector<fs::path> PluginRegistry::default_search_path() {
  std::vector<fs::path> out;
  if (const char* env = std::getenv("SPINVAR_PLUGIN_PATH")) {
    std::string s(env);
    std::size_t start = 0;
    while (start <= s.size()) {
      const std::size_t end = std::min(s.find(':', start), s.size());
      if (end > start) out.emplace_back(s.substr(start, end - start));
      start = end + 1;
    }
  }
  const fs::path bin(boost::dll::program_location().parent_path().string());
  out.push_back(bin / "plugins");  // the build tree
  // An installed spinvar: <prefix>/bin/spinvar and <prefix>/lib/spinvar/plugins.
  const fs::path installed = bin.parent_path() / "lib" / "spinvar" / "plugins";
  std::error_code ec;
  if (fs::is_directory(installed, ec)) out.push_back(installed);
  return out;
}

PluginRegistry::PluginRegistry(std::vector<fs::path> search) : search_(std::move(search)) {}

std::vector<PluginRegistry::Entry> PluginRegistry::list() const {
  std::vector<Entry> out;
  std::set<std::string> seen;
  for (const auto& dir : search_) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file() && e.path().extension() == ".so") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const auto& f : files)
      if (seen.insert(f.stem().string()).second) out.push_back({f.stem().string(), f});
  }
  return out;
}

std::shared_ptr<const ModelPlugin> PluginRegistry::load_file(const fs::path& file) const {
  auto loaded = std::make_shared<Loaded>();
  try {
    loaded->library = std::make_shared<boost::dll::shared_library>(
        file.string(), boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    throw InputError(file.string(), "", std::string("cannot load plugin library: ") + e.what());
  }
  if (!loaded->library->has(kFactory))
    throw InputError(file.string(), "",
                     std::string("not a spinvar plugin: no symbol '") + kFactory + "'");
  // The version first: a plugin built against another API must not be called into.
  if (!loaded->library->has(kVersion))
    throw InputError(file.string(), "",
                     std::string("plugin has no '") + kVersion +
                         "' symbol (built against a spinvar before plugin API versions); "
                         "rebuild it against this spinvar (plugin API version " +
                         std::to_string(kPluginApiVersion) + ")");
  const int version = loaded->library->get_alias<int()>(kVersion)();
  if (version != kPluginApiVersion)
    throw InputError(file.string(), "",
                     "plugin was built against plugin API version " + std::to_string(version) +
                         ", this spinvar has version " + std::to_string(kPluginApiVersion) +
                         "; rebuild the plugin against this spinvar");
  auto& factory = loaded->library->get_alias<std::shared_ptr<ModelPlugin>()>(kFactory);
  try {
    loaded->plugin = factory();
  } catch (const std::exception& e) {
    throw InputError(file.string(), "", std::string("plugin factory threw: ") + e.what());
  } catch (...) {
    throw InputError(file.string(), "", "plugin factory threw a non-standard exception");
  }
  if (!loaded->plugin) throw InputError(file.string(), "", "plugin factory returned nothing");
  std::shared_ptr<const ModelPlugin> plugin(loaded, loaded->plugin.get());
  // Its build phase at the default options, so that a plugin that throws while registering its
  // parameters or mechanism is reported here, by file, and not half-way through a study.
  try {
    (void)plugin->name();
    const Model probe(plugin);
  } catch (const std::exception& e) {
    throw InputError(file.string(), "",
                     std::string("plugin fails to build its model: ") + e.what());
  } catch (...) {
    throw InputError(file.string(), "", "plugin threw a non-standard exception while building");
  }
  return plugin;
}

std::shared_ptr<const ModelPlugin> PluginRegistry::load(const std::string& name) const {
  for (const auto& e : list()) {
    if (e.name != name) continue;
    auto p = load_file(e.file);
    if (p->name() != name)
      throw InputError(
          e.file.string(), "",
          "plugin file is named '" + name + "' but the plugin calls itself '" + p->name() + "'");
    return p;
  }
  std::vector<std::string> known;
  for (const auto& e : list()) known.push_back(e.name);
  throw InputError("", "",
                   "unknown plugin '" + name +
                       "' (found: " + (known.empty() ? "none" : detail::join_list(known)) +
                       "; searched " + folders(search_) + ")" + detail::suggestion(name, known));
}

}  // namespace spinvar
