// Shared by the fuzz targets: the loaders take paths, so each input is written
// to a file in a directory of this process's own (made once under $TMPDIR,
// reused for every input, removed at exit).
#pragma once

#include <atomic>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <sanitizer/allocator_interface.h>
#include <sanitizer/common_interface_defs.h>

namespace procamsim::fuzz {

// A live-heap limit that fails at the allocation crossing it, with its stack.
// libFuzzer's own -rss_limit_mb report first prints ASan's heap profile,
// which walks every block against every allocation stack: for a 2 GB heap of
// small blocks it ran for over 15 minutes and the input was never saved.
// Aborting here instead makes libFuzzer save it as a crash-* artifact. The
// default, 512 MB, fires before -rss_limit_mb=2048: for small blocks ASan's
// RSS is ~3x the live heap (yaml-cpp piling up nodes: 1.68 GB RSS at 537 MB).
// PROCAMSIM_FUZZ_HEAP_MB overrides it.
namespace heap_guard {
inline size_t LimitBytes() {
  static const size_t limit = [] {
    const char* mb = std::getenv("PROCAMSIM_FUZZ_HEAP_MB");
    return size_t(mb && *mb ? std::strtoull(mb, nullptr, 10) : 512) << 20;
  }();
  return limit;
}
inline void OnMalloc(const volatile void*, size_t size) {
  static std::atomic<unsigned> calls{0};
  static std::atomic<bool> fired{false};
  if (size < (1u << 20) && (calls.fetch_add(1, std::memory_order_relaxed) & 1023))
    return;  // check every 1024th
  if (__sanitizer_get_current_allocated_bytes() <= LimitBytes() || fired.exchange(true)) return;
  std::fprintf(stderr,
               "==procamsim-fuzz== live heap over %zu MB (PROCAMSIM_FUZZ_HEAP_MB) at this "
               "allocation of %zu bytes:\n",
               LimitBytes() >> 20, size);
  __sanitizer_print_stack_trace();
  std::abort();
}
inline void OnFree(const volatile void*) {}
inline const int installed = __sanitizer_install_malloc_and_free_hooks(OnMalloc, OnFree);
}  // namespace heap_guard

inline const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/procamsim-fuzz-XXXXXX";
    if (!mkdtemp(pattern.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(ScratchDir(), ec);
    });
    return std::filesystem::path(pattern);
  }();
  return dir;
}

// Writes the input to ScratchDir()/name (replacing the last one); returns its path.
inline std::string WriteInput(const uint8_t* data, size_t size, const std::string& name) {
  const std::string path = (ScratchDir() / name).string();
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || (size && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
  return path;
}

}  // namespace procamsim::fuzz
