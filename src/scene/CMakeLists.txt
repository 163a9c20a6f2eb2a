# tinygltf's implementation lives in Debian's shared libtinygltf; nlohmann_json
# builds the JSON of the streaming writer.
hrad_module(hrad_scene hrad_geometry hrad_util TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
target_include_directories(hrad_scene SYSTEM PRIVATE /usr/include/stb)
