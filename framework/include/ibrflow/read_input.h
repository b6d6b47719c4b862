// Reader errors of a node's inputs, named by port.
#pragma once

#include "ibrflow/node.h"

#include <exception>
#include <string>

namespace ibrflow {

// Runs a reader of input `port`'s artifact: its errors (which name the
// file) become NodeErrors that name the port too, the link to fix.
template <class F>
auto read_input(const char* port, F&& f) {
  try {
    return f();
  } catch (const NodeError&) {
    throw;
  } catch (const std::exception& e) {
    throw NodeError(std::string("input '") + port + "': " + e.what());
  }
}

}  // namespace ibrflow
