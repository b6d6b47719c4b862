// The scene import family, registered by plugins/scene:
//   ibr.scene.import   (files) -> scene   COLMAP text/binary, Bundler, NeRF into the scene form
// and the `ibrflow scene` command:
//   ibrflow scene info PATH [--json] [--format F] [--images DIR]
//   ibrflow scene topview PATH OUT.png [--size N] [--format F] [--images DIR]
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"
#include "ibrflow/scene_import/import.h"

#include <iosfwd>
#include <string>
#include <vector>

namespace ibrflow {

void register_scene_import_nodes(Registry& registry);
void register_scene_command(Registry& registry);

namespace scene_import {
// The import node's params: the scene's path as written in the graph and the
// options (images_dir likewise unresolved until the node resolves it).
struct ImportParams {
  std::filesystem::path path;
  ImportOptions options;
};
// Each param bound once to its ImportParams field.
const ParamTable<ImportParams>& param_table();

// The command itself, with its streams, for tests. Exit codes: 0 done,
// 1 usage or unwritable output, 2 bad input (the message says what).
int scene_command(const std::vector<std::string>& args, std::ostream& out, std::ostream& err);
}  // namespace scene_import

}  // namespace ibrflow
