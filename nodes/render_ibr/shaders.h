// GLSL sources of the IBR renderers (shaders.cpp). Every stage is kVersion,
// then kCamera where it uses the camera uniforms, then its own source.
#pragma once

namespace ibrflow::render_ibr::shaders {

extern const char* const kVersion;
extern const char* const kCamera;
extern const char* const kLayerVertex;
extern const char* const kLayerFragment;
extern const char* const kFullscreenVertex;
extern const char* const kBlendFragment;
extern const char* const kResolveFragment;
extern const char* const kRestrictFragment;
extern const char* const kInterpFragment;
extern const char* const kJacobiFragment;
extern const char* const kMeshVertex;
extern const char* const kMeshFragment;
extern const char* const kUlrFragment;

}  // namespace ibrflow::render_ibr::shaders
