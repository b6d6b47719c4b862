// GLSL sources of the synthetic renderer (shaders.cpp). Each stage is
// kCommon followed by its own source.
#pragma once

namespace ibrflow::scene_synthetic::shaders {

extern const char* const kCommon;
extern const char* const kSceneVertex;
extern const char* const kSceneFragment;
extern const char* const kSkyVertex;
extern const char* const kSkyFragment;

}  // namespace ibrflow::scene_synthetic::shaders
