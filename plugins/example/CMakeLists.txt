# An ibrflow node plugin built outside the ibrflow tree: copy this folder,
# rename the plugin and its node types, and build it against an installed
# ibrflow (see README.md).
cmake_minimum_required(VERSION 3.20)
project(ibrflow_example_plugin CXX)

find_package(ibrflow REQUIRED)

# A MODULE library example.so with only its ibrflow_plugin() entry point
# exported; C++20 is set by the function.
ibrflow_add_plugin(example SOURCES example.cpp)
target_compile_options(example PRIVATE -Wall -Wextra -Wpedantic)
