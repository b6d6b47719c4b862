// The image plugin (image.so): test pattern, blur, resize and image metrics.
#include "ibrflow/image/nodes.h"
#include "ibrflow/plugin.h"

IBRFLOW_PLUGIN("image") { ibrflow::register_image_nodes(registry); }
