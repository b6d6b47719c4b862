# ibr.mesh.semiconvex: the semi-convex hull of a CAD model (Güney & Geiger
# 2015, thesis §4.4.5), a closed sphere-topology wrap for ARAP morphing;
# hull.h is the library the morph node calls too. CGAL stays in hull.cpp.
# Registered by plugins/objects.
ibrflow_add_node_family(ibrflow_mesh_semiconvex
  SOURCES hull.cpp nodes.cpp surface.cpp
  PUBLIC ibrflow::core ibrflow::data
  PRIVATE ibrflow_cad_database CGAL::CGAL CGAL::Eigen3_support)
# GCC 12 takes the Eigen 4x4 quadrics that CGAL's Garland-Heckbert policies
# default-construct (and then fill) for maybe-uninitialized: a false positive.
set_source_files_properties(hull.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
