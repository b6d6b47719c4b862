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

// Puts the bytes of `from` at `to`: a hard link when both are on one file
// system, as a merge's chunk entries and its own entry are in one cache
// (copying them was most of a 1,000-view merge), else a copy. Cache entries
// are never written in place, so sharing their files is safe; a file damaged
// in one is damaged in both, and both fail their check.
void link_or_copy(const std::filesystem::path& from, const std::filesystem::path& to);

// Entries in chunk order; every file NNNN.* renumbered to its view's place
// over all chunks and copied (its entry's fields renamed with it); other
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
