// Joins the per-view artifacts that chunks of a node parallel over views
// wrote (NodeType::chunking) into the artifact one run over every view
// writes: an index JSON {"views": [entries]} with files NNNN.<suffix> of
// view NNNN (superpixels, depth samples, planes, features).
#pragma once

#include "ibrflow/artifact.h"

#include <map>
#include <string>
#include <vector>

namespace ibrflow::data {

// Entries in chunk order; every file NNNN.* renumbered to its view's place
// over all chunks and linked (ArtifactWriter::link: a merge's chunk entries
// and its own are in one cache, and copying them was most of a 1,000-view
// merge; cache entries are never written in place, so sharing their files
// is safe), its entry's fields renamed with it; other
// files of the index's top level copied from the first chunk. Meta: integers
// add up (counts), arrays are joined (per-view lists), objects merge by the
// same rules, strings and booleans must agree; numbers with a fraction are
// left out (the node's merge computes them); "producer" is the framework's. Throws DataError naming
// the chunk and field when chunks disagree or a file is not per view.
void merge_view_sets(ArtifactWriter& out, const std::vector<const Artifact*>& chunks, const std::string& index_file);
// The same over output `port` of each chunk (what NodeType::chunking's merge gets).
void merge_view_sets(ArtifactWriter& out, const std::vector<std::map<std::string, Artifact>>& chunks,
                     const std::string& port, const std::string& index_file);

}  // namespace ibrflow::data
