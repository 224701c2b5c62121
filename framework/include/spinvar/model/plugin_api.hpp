#pragma once
// The one header a model plugin includes: the plugin interface (ModelPlugin, ModelBuilder,
// Value, the mechanism's parts and the helpers of parts.hpp, ParameterValues, the closed-form
// reference types) and the macro that exports a plugin class. See plugins/README.md for a
// plugin written from scratch.
#include <boost/dll/alias.hpp>
#include <memory>

#include "spinvar/model/model.hpp"
#include "spinvar/model/parts.hpp"

// Exports a plugin class (default-constructible, derived from spinvar::ModelPlugin) from a
// shared library: its factory and the plugin API version it was built against, which the
// registry checks before it calls the factory.
#define SPINVAR_EXPORT_PLUGIN(Class)                                           \
  namespace spinvar_plugin_export {                                            \
  inline std::shared_ptr<spinvar::ModelPlugin> create_plugin() {               \
    return std::make_shared<Class>();                                          \
  }                                                                            \
  inline int plugin_api_version() { return spinvar::kPluginApiVersion; }       \
  }                                                                            \
  BOOST_DLL_ALIAS(spinvar_plugin_export::create_plugin, spinvar_create_plugin) \
  BOOST_DLL_ALIAS(spinvar_plugin_export::plugin_api_version, spinvar_plugin_api_version)
