// What a plugin shared library exports. One C entry point, ibrflow_plugin(),
// returns a plain C struct, so the host can check the ABI before it touches
// any C++ object of the plugin.
//
//   IBRFLOW_PLUGIN("my-plugin") {
//     registry.add(my_node_type());
//   }
#pragma once

#include "ibrflow/registry.h"

#include <cstdint>

// Bump when NodeType, NodeContext, Artifact or Registry change layout.
#define IBRFLOW_PLUGIN_ABI 1u

extern "C" {
struct IbrflowPluginInfo {
  std::uint32_t abi;
  const char* name;
  // Registers the plugin's node types; returns nullptr or an error message.
  const char* (*register_types)(ibrflow::Registry* registry);
};
typedef const IbrflowPluginInfo* (*IbrflowPluginEntry)();
}

#define IBRFLOW_PLUGIN_ENTRY_NAME "ibrflow_plugin"

#define IBRFLOW_PLUGIN(NAME)                                                                    \
  static void ibrflow_register_types_(ibrflow::Registry& registry);                             \
  static const char* ibrflow_register_c_(ibrflow::Registry* r) {                                \
    static thread_local std::string err;                                                        \
    try {                                                                                       \
      ibrflow_register_types_(*r);                                                              \
      return nullptr;                                                                           \
    } catch (const std::exception& e) {                                                         \
      err = e.what();                                                                           \
      return err.c_str();                                                                       \
    }                                                                                           \
  }                                                                                             \
  extern "C" __attribute__((visibility("default"))) const IbrflowPluginInfo* ibrflow_plugin() { \
    static const IbrflowPluginInfo info{IBRFLOW_PLUGIN_ABI, NAME, &ibrflow_register_c_};        \
    return &info;                                                                               \
  }                                                                                             \
  static void ibrflow_register_types_(ibrflow::Registry& registry)
