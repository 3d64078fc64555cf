// Heap-allocation counter for the allocation-free checks (tests/common, tests/planner).
// Counts, while g_count_allocs is set, operator new (the standard library's containers) and,
// through the linker's --wrap (each test program links with -Wl,--wrap=malloc,--wrap=calloc,
// --wrap=realloc), malloc / calloc / realloc called from the statically linked trajlut
// libraries, which is where Eigen's dynamic matrices allocate.
// It defines the global operator new and the __wrap_ functions: include it in exactly one
// source file of a test program.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<bool> g_count_allocs{false};
std::atomic<long> g_allocs{0};
}  // namespace
extern "C" {
void* __real_malloc(std::size_t n);
void* __real_calloc(std::size_t n, std::size_t size);
void* __real_realloc(void* p, std::size_t n);
void* __wrap_malloc(std::size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t n, std::size_t size) {
  if (g_count_allocs) ++g_allocs;
  return __real_calloc(n, size);
}
void* __wrap_realloc(void* p, std::size_t n) {
  if (g_count_allocs) ++g_allocs;
  return __real_realloc(p, n);
}
}
void* operator new(std::size_t n) {
  if (g_count_allocs) ++g_allocs;
  if (void* p = __real_malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// The operator new above returns malloc's memory, so free is its matching release
// (GCC cannot see that through the replacement and warns).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
