# Generates demo_defaults.hpp holding the default radar and scene as string literals, so that
# `drn demo` needs no files at run time.
file(READ ${RADAR} radar_text)
file(READ ${SCENE} scene_text)
file(WRITE ${OUT} "#pragma once\n// Generated from ${RADAR} and ${SCENE} by apps/embed_defaults.cmake.\n"
  "namespace drn::cli {\ninline constexpr const char* kDefaultRadarCfg = R\"drn_embed(${radar_text})drn_embed\";\n"
  "inline constexpr const char* kDefaultScene = R\"drn_embed(${scene_text})drn_embed\";\n}\n")
