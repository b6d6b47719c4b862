// Params named once: a node type's descriptor must hold its options struct's
// defaults, so a default edited in one place but not the other fails here.
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <gtest/gtest.h>

#include <string>

namespace ibrflow::test {

// The descriptor's defaults are the struct's, param for param and in order,
// and reading them back gives the struct's params again.
template <class O>
void expect_struct_defaults(const Registry& registry, const std::string& type, const ParamTable<O>& table,
                            const O& defaults = O{}) {
  const NodeType* t = registry.find(type);
  ASSERT_NE(t, nullptr) << type;
  EXPECT_EQ(table.write(defaults), t->default_params()) << type;
  EXPECT_EQ(table.write(table.read(t->default_params())), t->default_params()) << type;
}

}  // namespace ibrflow::test
