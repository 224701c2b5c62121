#pragma once
// Model plugins: shared libraries found on a search path and loaded at run time (Boost.DLL).
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "spinvar/model/model.hpp"

namespace spinvar {

class PluginRegistry {
 public:
  // SPINVAR_PLUGIN_PATH (':'-separated) first, then the plugins/ folder beside the running
  // program (the build's plugin folder), then <prefix>/lib/spinvar/plugins if the program is
  // an installed <prefix>/bin/spinvar.
  static std::vector<std::filesystem::path> default_search_path();

  explicit PluginRegistry(std::vector<std::filesystem::path> search = default_search_path());

  struct Entry {
    std::string name;
    std::filesystem::path file;
  };
  // Plugin files on the search path, first occurrence of each name wins.
  std::vector<Entry> list() const;

  // Loads the plugin named `name` (file <name>.so). The library stays loaded while anything
  // made by it lives. Throws InputError naming the plugin and the folders searched, or naming
  // the file and the reason: not a shared library, no factory, another plugin API version,
  // a factory or build phase that throws.
  std::shared_ptr<const ModelPlugin> load(const std::string& name) const;
  std::shared_ptr<const ModelPlugin> load_file(const std::filesystem::path& file) const;

  const std::vector<std::filesystem::path>& search_path() const { return search_; }

 private:
  std::vector<std::filesystem::path> search_;
};

}  // namespace spinvar
