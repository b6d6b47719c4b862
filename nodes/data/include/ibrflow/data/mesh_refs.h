// The files a mesh file names: an OBJ's material libraries, their texture
// maps, a glTF's buffers and images. Node types taking a mesh path give this
// to ParamSpec::references so that exactly these files (and not the mesh's
// whole folder) are part of the cache key.
#pragma once

#include <filesystem>
#include <vector>

namespace ibrflow::data {

// Resolved against the folder of the file that names them; order as named,
// each once. Files that do not exist are listed too (the key then records
// them as missing). Unknown formats (PLY, STL, GLB) name nothing. Never
// throws for a file it cannot read: that file names nothing.
std::vector<std::filesystem::path> mesh_references(const std::filesystem::path& mesh);

}  // namespace ibrflow::data
