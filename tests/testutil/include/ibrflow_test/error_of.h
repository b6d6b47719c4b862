// Runs a callable that must throw E and returns the message, so a test can
// check that an error names what is wrong.
#pragma once

#include <gtest/gtest.h>

#include <string>

namespace ibrflow::test {

template <class E, class F>
std::string error_of(F&& fn) {
  try {
    fn();
  } catch (const E& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected an exception";
  return {};
}

}  // namespace ibrflow::test
