#include "trajlut/planner/collision_chain.h"

#include <cstring>
#include <stdexcept>

namespace trajlut::planner {
namespace {

// GCC vector extensions: element-wise IEEE operations in the written order
// (no reassociation; no contraction: the target builds with -ffp-contract=off),
// lowered to one AVX-512, two AVX2 or four SSE2 registers by the entry point.
typedef double Lanes __attribute__((vector_size(kChainLanes * sizeof(double))));
typedef long long Mask __attribute__((vector_size(kChainLanes * sizeof(long long))));

[[gnu::always_inline]] inline Lanes load(const double* p) {
  Lanes v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline Mask load(const long long* p) {
  Mask v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
[[gnu::always_inline]] inline void store(double* p, Lanes v) { std::memcpy(p, &v, sizeof v); }
// v where m is all ones, +0 elsewhere (bitwise: no arithmetic on v).
[[gnu::always_inline]] inline Lanes select(Mask m, Lanes v) { return reinterpret_cast<Lanes>(reinterpret_cast<Mask>(v) & m); }

// The kernel, compiled into each ISA's entry point below (always inlined, so
// its vector operations take the entry point's target).
[[gnu::always_inline]] inline void chain_term_body(const ChainTerm& t, double* acc) {
  const int njp = t.njp;
  const double n0 = t.n_W[0], n1 = t.n_W[1], n2 = t.n_W[2];
  if (t.n_sides > 0) {
    for (int j0 = 0; j0 < njp; j0 += kChainLanes) {
      const Lanes a0 = load(t.axis_W + j0), a1 = load(t.axis_W + njp + j0), a2 = load(t.axis_W + 2 * njp + j0);
      const Lanes p0 = load(t.p_WJ + j0), p1 = load(t.p_WJ + njp + j0), p2 = load(t.p_WJ + 2 * njp + j0);
      const Mask revolute = load(t.revolute + j0);
      // n . a_j: the prismatic column.
      const Lanes along_axis = (a0 * n0 + a1 * n1) + a2 * n2;
      Lanes g = {};
      for (int s = 0; s < t.n_sides; ++s) {
        const ChainSide& side = t.side[s];
        const Lanes d0 = side.w_W[0] - p0, d1 = side.w_W[1] - p1, d2 = side.w_W[2] - p2;
        // c = a_j x (w - p_j), then n . c: the revolute column.
        const Lanes c0 = a1 * d2 - a2 * d1, c1 = a2 * d0 - a0 * d2, c2 = a0 * d1 - a1 * d0;
        const Lanes about_axis = (c0 * n0 + c1 * n1) + c2 * n2;
        const Lanes column = select(revolute, about_axis) + select(~revolute, along_axis);
        g += select(load(side.moves + j0), side.sign * column);
      }
      const Lanes wgj = t.weight * g;
      for (int i = t.basis_lo; i < t.basis_hi; ++i) {
        double* a = acc + (i - 2) * njp + j0;
        store(a, load(a) + wgj * t.N[i]);
      }
    }
  }
  if (t.base_cols > 0) {
    const double* D = t.D_base;
    const int ld = t.ld;
    const double w0 = t.wg[0], w1 = t.wg[1], w2 = t.wg[2], w3 = t.wg[3], w4 = t.wg[4], w5 = t.wg[5];
    for (int z = 0; z < t.base_cols; z += kChainLanes) {
      const Lanes even = w0 * load(D + z) + (w2 * load(D + 2 * ld + z) + w4 * load(D + 4 * ld + z));
      const Lanes odd = w1 * load(D + ld + z) + (w3 * load(D + 3 * ld + z) + w5 * load(D + 5 * ld + z));
      store(acc + z, load(acc + z) + (even + odd));
    }
  }
}


__attribute__((target("avx512f"))) void chain_term_avx512(const ChainTerm& t, double* acc) { chain_term_body(t, acc); }
__attribute__((target("avx2"))) void chain_term_avx2(const ChainTerm& t, double* acc) { chain_term_body(t, acc); }
void chain_term_sse2(const ChainTerm& t, double* acc) { chain_term_body(t, acc); }

using ChainFn = void (*)(const ChainTerm&, double*);
ChainFn chain_fn(ChainIsa isa) {
  switch (isa) {
    case ChainIsa::kAvx512: return chain_term_avx512;
    case ChainIsa::kAvx2: return chain_term_avx2;
    case ChainIsa::kSse2: return chain_term_sse2;
  }
  return chain_term_sse2;
}

}  // namespace

bool chain_isa_supported(ChainIsa isa) {
  __builtin_cpu_init();
  switch (isa) {
    case ChainIsa::kAvx512: return __builtin_cpu_supports("avx512f");
    case ChainIsa::kAvx2: return __builtin_cpu_supports("avx2");
    case ChainIsa::kSse2: return true;  // x86-64 baseline
  }
  return false;
}

void add_chain_term(const ChainTerm& t, double* acc) {
  static const ChainFn fn = chain_fn(chain_isa_supported(ChainIsa::kAvx512) ? ChainIsa::kAvx512
                                     : chain_isa_supported(ChainIsa::kAvx2) ? ChainIsa::kAvx2
                                                                            : ChainIsa::kSse2);
  fn(t, acc);
}

void add_chain_term(ChainIsa isa, const ChainTerm& t, double* acc) {
  if (!chain_isa_supported(isa)) throw std::invalid_argument("add_chain_term: this CPU lacks the requested ISA");
  chain_fn(isa)(t, acc);
}

}  // namespace trajlut::planner
