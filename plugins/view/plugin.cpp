// The interactive viewer plugin (view.so): the `ibrflow view` command around
// the selective-IBR renderers. Apart from selective.so, so that batch runs and
// `ibrflow nodes` need no window system (GLFW, X11) on a headless machine.
#include "ibrflow/plugin.h"
#include "ibrflow/viewer/viewer.h"

IBRFLOW_PLUGIN("view") { ibrflow::register_viewer_command(registry); }
