// The model database node:
//   ibr.cad.database  -> database   normalised meshes, renders, descriptors
#pragma once

#include "ibrflow/cad_database/build.h"
#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

namespace ibrflow {

void register_cad_database_nodes(Registry& registry);

namespace cad_database {
// Each param bound once to its BuildOptions field.
const ParamTable<BuildOptions>& param_table();
}  // namespace cad_database

}  // namespace ibrflow
