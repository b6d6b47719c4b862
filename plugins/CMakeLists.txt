# The plugin list: one line per plugin (a shared library loaded at run time),
# naming the node families it registers. A new family links here and gets one
# register call in its plugin's plugin.cpp. plugins/example is the out-of-tree
# template: it is built by a test against the installed package, not here.
ibrflow_add_plugin(plugin_image     OUTPUT_NAME image     SOURCES image/plugin.cpp     LINK ibrflow_image)
ibrflow_add_plugin(plugin_scene     OUTPUT_NAME scene     SOURCES scene/plugin.cpp     LINK ibrflow_scene_import ibrflow_scene_colmap ibrflow_scene_split ibrflow_mvs ibrflow_scene_triangulate ibrflow_color_harmonize)
ibrflow_add_plugin(plugin_synthetic OUTPUT_NAME synthetic SOURCES synthetic/plugin.cpp LINK ibrflow_scene_synthetic ibrflow_scene_assets)
ibrflow_add_plugin(plugin_selective OUTPUT_NAME selective SOURCES selective/plugin.cpp LINK ibrflow_segment_slic ibrflow_depth_samples ibrflow_floor ibrflow_depth_synthesis ibrflow_planes ibrflow_select_bayes ibrflow_render_ibr)
ibrflow_add_plugin(plugin_video     OUTPUT_NAME video     SOURCES video/plugin.cpp     LINK ibrflow_render_path)
ibrflow_add_plugin(plugin_eval      OUTPUT_NAME eval      SOURCES eval/plugin.cpp      LINK ibrflow_eval)
ibrflow_add_plugin(plugin_depth     OUTPUT_NAME depth     SOURCES depth/plugin.cpp     LINK ibrflow_feature_daisy ibrflow_depth_errors ibrflow_depth_correct ibrflow_depth_learn)
ibrflow_add_plugin(plugin_objects   OUTPUT_NAME objects   SOURCES objects/plugin.cpp   LINK ibrflow_cad_database ibrflow_detect_cars
  ibrflow_detect_multiview ibrflow_cad_retrieve ibrflow_pose_initial ibrflow_detect_dnn ibrflow_eval_objects
  ibrflow_mesh_semiconvex ibrflow_pose_align ibrflow_eval_cars ibrflow_mesh_morph ibrflow_render_mixed)

# Every plugin above: what the CLI needs to run any shipped graph, what tests
# that run the binary depend on, and what `tools/quickstart.sh demo` builds.
# view.so (the `ibrflow view` window) is the framework's: framework/view.
add_custom_target(ibrflow_plugins DEPENDS plugin_image plugin_scene plugin_synthetic plugin_selective plugin_video
  plugin_eval plugin_objects plugin_depth)
if(TARGET plugin_view)
  add_dependencies(ibrflow_plugins plugin_view)
endif()

if(IBRFLOW_BUILD_TESTS)
  # Batch plugins load on a machine without a window system: only view.so
  # (and the editor) may need GLFW.
  find_program(IBRFLOW_READELF readelf REQUIRED)
  add_test(NAME plugins.batch_plugins_need_no_glfw
    COMMAND sh -c "for p in \"$@\"; do if ${IBRFLOW_READELF} -d \"$p\" | grep -i 'NEEDED.*glfw'; then echo \"$p needs GLFW\"; exit 1; fi; done"
            sh $<TARGET_FILE:plugin_image> $<TARGET_FILE:plugin_scene> $<TARGET_FILE:plugin_synthetic>
            $<TARGET_FILE:plugin_selective> $<TARGET_FILE:plugin_video> $<TARGET_FILE:plugin_eval>
            $<TARGET_FILE:plugin_objects> $<TARGET_FILE:plugin_depth>)
  # The renderers and the benchmark load without OpenCV's video I/O (its
  # FFmpeg and GStreamer closure): only video.so may need it.
  add_test(NAME plugins.only_video_plugin_needs_videoio
    COMMAND sh -c "for p in \"$@\"; do if ${IBRFLOW_READELF} -d \"$p\" | grep -i 'NEEDED.*videoio'; then echo \"$p needs videoio\"; exit 1; fi; done"
            sh $<TARGET_FILE:plugin_image> $<TARGET_FILE:plugin_scene> $<TARGET_FILE:plugin_synthetic>
            $<TARGET_FILE:plugin_selective> $<TARGET_FILE:plugin_eval> $<TARGET_FILE:plugin_objects>
            $<TARGET_FILE:plugin_depth>)
endif()
