ibrflow_add_plugin(plugin_eval SOURCES plugin.cpp LINK ibrflow_eval_nodes)
set_target_properties(plugin_eval PROPERTIES OUTPUT_NAME eval)
