// tinygltf's implementation, compiled with the fuzz build's instrumentation;
// these definitions take precedence over Debian's libtinygltf.so.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
