// A plugin built against a different ABI: the host must refuse it unread.
#include "ibrflow/plugin.h"

extern "C" __attribute__((visibility("default"))) const IbrflowPluginInfo* ibrflow_plugin() {
  static const IbrflowPluginInfo info{IBRFLOW_PLUGIN_ABI + 41, "bad-abi", nullptr};
  return &info;
}
