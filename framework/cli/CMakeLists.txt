# The `ibrflow` command-line tool: build/bin/ibrflow, installed to bin/.
add_executable(ibrflow
  main.cpp
  cmd_nodes.cpp
  cmd_validate.cpp
  cmd_run.cpp
  cmd_run_chunk.cpp
  cmd_submit.cpp
  slurm.cpp
  cmd_sweep.cpp
  run_common.cpp
  signals.cpp
  progress.cpp
  export.cpp
)
target_compile_definitions(ibrflow PRIVATE IBRFLOW_VERSION="${PROJECT_VERSION}")
target_link_libraries(ibrflow PRIVATE ibrflow::core CLI11::CLI11 TBB::tbb Threads::Threads)
install(TARGETS ibrflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
