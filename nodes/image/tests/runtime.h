// Moved: the runtime test helper is shared by every node family.
#pragma once
#include "ibrflow_test/runtime.h"
