// Small real nodes for testing the runtime: arithmetic on Value artifacts,
// a node that throws, one that waits for cancellation, one that counts runs.
// Not installed and not in the default plugin folder, so users never see them.
#pragma once

#include "ibrflow/registry.h"

#include <atomic>
#include <filesystem>

namespace ibrflow::testnodes {

// test.const   (param value: float)                     -> out: value
// test.add     (a, b: value; b optional, param bias)     -> out: value (a + b + bias)
// test.sum     (in: multi value)                         -> out: value (sum, in link order list)
// test.fail    (in: value optional; param message)       -> throws NodeError(message)
// test.wait    (in: value optional; param seconds)       -> waits, checking cancellation every 1 ms
// test.wait_alone (as test.wait, exclusive: runs with no other node at once)
// test.file    (param path: input file)                  -> out: value (file size)
// test.items   (n: value; params seconds, fail_item, fail_marker) -> out: sum of i*i, i < n;
//              chunked over the n items (block 3), NNNN.item.json per item
void register_all(Registry& r);

// How many times each test node's run() was called in this process.
std::atomic<int>& run_count();
// How many items test.items computed in this process.
std::atomic<int>& item_count();

// Reads the number stored in a Value artifact written by these nodes.
double read_value(const std::filesystem::path& artifact_dir);

}  // namespace ibrflow::testnodes
