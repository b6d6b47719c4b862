// The scene plugin (scene.so): scene import, COLMAP, split, triangulation,
// multi-view stereo and colour harmonization nodes and the `ibrflow scene` command. One register_* call per scene node
// family.
#include "ibrflow/color_harmonize/nodes.h"
#include "ibrflow/mvs/nodes.h"
#include "ibrflow/plugin.h"
#include "ibrflow/scene_colmap/nodes.h"
#include "ibrflow/scene_import/nodes.h"
#include "ibrflow/scene_split/nodes.h"
#include "ibrflow/scene_triangulate/nodes.h"

IBRFLOW_PLUGIN("scene") {
  ibrflow::register_scene_import_nodes(registry);
  ibrflow::scene_colmap::register_scene_colmap_nodes(registry);
  ibrflow::register_scene_split_nodes(registry);
  ibrflow::register_mvs_nodes(registry);
  ibrflow::scene_triangulate::register_scene_triangulate_nodes(registry);
  ibrflow::color_harmonize::register_color_harmonize_nodes(registry);
  ibrflow::register_scene_command(registry);
}
