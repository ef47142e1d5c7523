// aerialswing core: batch loops over arrays of primitives, split over std::thread workers.
//
// Host only (not AERIALSWING_HD). Arrays are row-major (N, 3) doubles and (N,) doubles given as
// views: a pointer and a row stride in doubles (3 for a full array, 0 to broadcast one row).
// The kernels allocate nothing per primitive; the caller owns every buffer.
#pragma once

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

#include "block.hpp"
#include "feasibility.hpp"
#include "primitive.hpp"

// Host loops that vectorise are compiled once per x86-64 level with GCC on Linux (target_clones,
// chosen at load time); without FMA contraction (-ffp-contract=off) every clone computes the same
// bits. `flatten` inlines the kernels into each clone. Such functions are `static` (one resolver
// per translation unit) and [[maybe_unused]].
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__CUDACC__)
#define AERIALSWING_HOST_CLONES \
  __attribute__((flatten, target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define AERIALSWING_HOST_CLONES
#endif

namespace aerialswing {

/// (N, 3) or broadcast (1, 3) view: element (i, k) = data[i * stride + k], stride 3 or 0.
struct Vec3View {
  const double* data = nullptr;
  std::size_t stride = 3;
  const double* row(std::size_t i) const { return data + i * stride; }
};

/// (N,) or broadcast scalar view: element i = data[i * stride], stride 1 or 0.
struct ScalarView {
  const double* data = nullptr;
  std::size_t stride = 1;
  double at(std::size_t i) const { return data[i * stride]; }
};

/// Start states, coefficients and durations of N primitives (as stored by the Python Batch).
struct PrimitiveArrays {
  Vec3View p0, v0, a0, alpha, beta, gamma;
  ScalarView duration;

  Primitive get(std::size_t i) const {
    Primitive p;
    const double *P = p0.row(i), *V = v0.row(i), *A = a0.row(i);
    const double *al = alpha.row(i), *be = beta.row(i), *ga = gamma.row(i);
    for (int k = 0; k < 3; ++k) {
      p.p0[k] = P[k];
      p.v0[k] = V[k];
      p.a0[k] = A[k];
      p.alpha[k] = al[k];
      p.beta[k] = be[k];
      p.gamma[k] = ga[k];
    }
    p.duration = duration.at(i);
    return p;
  }
};

/// Number of workers: `threads` <= 0 means all hardware threads; never more than one worker per
/// `min_chunk` items.
inline int worker_count(std::size_t n, int threads, std::size_t min_chunk = 2048) {
  int hw = static_cast<int>(std::thread::hardware_concurrency());
  if (hw <= 0) hw = 1;
  int t = threads > 0 ? threads : hw;
  const std::size_t by_size = std::max<std::size_t>(1, n / std::max<std::size_t>(1, min_chunk));
  if (static_cast<std::size_t>(t) > by_size) t = static_cast<int>(by_size);
  return std::max(1, t);
}

/// Run body(begin, end) over [0, n) in contiguous chunks on `threads` workers (the calling
/// thread is one of them). The chunks are claimed one after another from a shared counter rather
/// than split evenly up front: on a machine whose cores run at different speeds (a VM whose
/// second core is sometimes worth half the first, measured on the project's machine), the
/// faster worker takes more chunks instead of waiting for the slower one. About 8 chunks per
/// worker, none smaller than `min_chunk` items. The bodies compute each item on its own, so
/// results do not depend on which worker runs which chunk.
template <class Body>
void parallel_for(std::size_t n, int threads, const Body& body, std::size_t min_chunk = 2048) {
  const int t = worker_count(n, threads, min_chunk);
  if (t <= 1) {
    body(std::size_t(0), n);
    return;
  }
  constexpr std::size_t kChunksPerWorker = 8;
  const std::size_t chunk = std::max<std::size_t>(
      min_chunk, (n + kChunksPerWorker * static_cast<std::size_t>(t) - 1) /
                     (kChunksPerWorker * static_cast<std::size_t>(t)));
  std::atomic<std::size_t> next{0};
  auto worker = [&]() {
    for (;;) {
      const std::size_t b = next.fetch_add(chunk, std::memory_order_relaxed);
      if (b >= n) return;
      body(b, std::min(n, b + chunk));
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(t - 1));
  for (int w = 1; w < t; ++w) pool.emplace_back(worker);
  worker();
  for (auto& th : pool) th.join();
}

/// Primitives [b, e) from one start state (P, V, A) to fully fixed ends (pf, vf, af rows 3i..3i+2,
/// durations T[i]): solve_axis_fixed per axis, no branches, so the loop vectorises. The same
/// values as the general loop below (solve_axis's fixed case is solve_axis_fixed).
/// cost_out may be null (no cost).
[[maybe_unused]] AERIALSWING_HOST_CLONES static void solve_fixed_range(
    const double (&P)[3], const double (&V)[3], const double (&A)[3], const double* __restrict pf,
    const double* __restrict vf, const double* __restrict af, const double* __restrict T,
    std::size_t b, std::size_t e, double* __restrict alpha_out, double* __restrict beta_out,
    double* __restrict gamma_out, double* __restrict cost_out) {
  const double p0[3] = {P[0], P[1], P[2]}, v0[3] = {V[0], V[1], V[2]}, a0[3] = {A[0], A[1], A[2]};
  if (cost_out == nullptr) {
    for (std::size_t i = b; i < e; ++i) {
      const double t = T[i], iT = 1.0 / t;
      for (int k = 0; k < 3; ++k) {
        const AxisCoefficients x = solve_axis_fixed(p0[k], v0[k], a0[k], pf[3 * i + k],
                                                    vf[3 * i + k], af[3 * i + k], t, iT);
        alpha_out[3 * i + k] = x.alpha;
        beta_out[3 * i + k] = x.beta;
        gamma_out[3 * i + k] = x.gamma;
      }
    }
    return;
  }
  for (std::size_t i = b; i < e; ++i) {
    const double t = T[i], iT = 1.0 / t;
    double c = 0.0;
    for (int k = 0; k < 3; ++k) {
      const AxisCoefficients x =
          solve_axis_fixed(p0[k], v0[k], a0[k], pf[3 * i + k], vf[3 * i + k], af[3 * i + k], t, iT);
      alpha_out[3 * i + k] = x.alpha;
      beta_out[3 * i + k] = x.beta;
      gamma_out[3 * i + k] = x.gamma;
      c += axis_cost(x.alpha, x.beta, x.gamma, t);
    }
    cost_out[i] = c;
  }
}

/// True when none of x[0, n) is NaN (a vectorised pass).
inline bool no_nan(const double* __restrict x, std::size_t n) {
  std::size_t bad = 0;
  for (std::size_t i = 0; i < n; ++i) bad += x[i] != x[i];
  return bad == 0;
}

/// Solve N primitives. pf/vf/af entries NaN = free. Outputs (N, 3) contiguous; cost_out may be
/// null (then no cost is computed). The common planner case — one start state, every end fully
/// fixed — takes the branch-free loop block by block (same values).
inline void solve_batch(std::size_t n, Vec3View p0, Vec3View v0, Vec3View a0, Vec3View pf,
                        Vec3View vf, Vec3View af, ScalarView duration, double* alpha_out,
                        double* beta_out, double* gamma_out, double* cost_out, int threads) {
  const bool one_start = p0.stride == 0 && v0.stride == 0 && a0.stride == 0 && pf.stride == 3 &&
                         vf.stride == 3 && af.stride == 3 && duration.stride == 1;
  parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
    constexpr std::size_t kBlock = 512;
    for (std::size_t s = b; s < e; s += kBlock) {
      const std::size_t t = std::min(e, s + kBlock);
      if (one_start && no_nan(pf.data + 3 * s, 3 * (t - s)) &&
          no_nan(vf.data + 3 * s, 3 * (t - s)) && no_nan(af.data + 3 * s, 3 * (t - s))) {
        const double P[3] = {p0.data[0], p0.data[1], p0.data[2]};
        const double V[3] = {v0.data[0], v0.data[1], v0.data[2]};
        const double A[3] = {a0.data[0], a0.data[1], a0.data[2]};
        solve_fixed_range(P, V, A, pf.data, vf.data, af.data, duration.data, s, t, alpha_out,
                          beta_out, gamma_out, cost_out);
        continue;
      }
      for (std::size_t i = s; i < t; ++i) {
        const double *P = p0.row(i), *V = v0.row(i), *A = a0.row(i);
        const double *Pf = pf.row(i), *Vf = vf.row(i), *Af = af.row(i);
        const double T = duration.at(i);
        double c = 0.0;
        for (int k = 0; k < 3; ++k) {
          const AxisCoefficients x = solve_axis(P[k], V[k], A[k], Pf[k], Vf[k], Af[k], T);
          alpha_out[3 * i + k] = x.alpha;
          beta_out[3 * i + k] = x.beta;
          gamma_out[3 * i + k] = x.gamma;
          if (cost_out) c += axis_cost(x.alpha, x.beta, x.gamma, T);
        }
        if (cost_out) cost_out[i] = c;
      }
    }
  });
}

/// Cost of N primitives.
inline void cost_batch(std::size_t n, const PrimitiveArrays& prims, double* cost_out,
                       int threads) {
  parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const double *al = prims.alpha.row(i), *be = prims.beta.row(i), *ga = prims.gamma.row(i);
      const double T = prims.duration.at(i);
      cost_out[i] = axis_cost(al[0], be[0], ga[0], T) + axis_cost(al[1], be[1], ga[1], T) +
                    axis_cost(al[2], be[2], ga[2], T);
    }
  });
}

/// Block fast path (block.hpp): prove primitives [i0, i0 + count) FEASIBLE (count <= kBlock);
/// bit l set when i0 + l is proven. One version per vector width W.
/// `setup`/`stored`: check()'s root-level set-up of the primitives with a bit set in `stored`
/// (for check_given).
template <int W>
AERIALSWING_LANE unsigned prove_block_w(const PrimitiveArrays& prims, std::size_t i0, int count,
                                        const block::Plan& plan, detail::SetupLanes& setup,
                                        unsigned& stored) {
  return plan.decide ? block::prove_block<W, true>(prims, i0, count, plan, setup, stored)
                     : block::prove_block<W, false>(prims, i0, count, plan, setup, stored);
}
using ProveBlockFn = unsigned (*)(const PrimitiveArrays&, std::size_t, int, const block::Plan&,
                                  detail::SetupLanes&, unsigned&);
inline unsigned prove_block_base(const PrimitiveArrays& p, std::size_t i, int c,
                                 const block::Plan& plan, detail::SetupLanes& setup,
                                 unsigned& stored) {
  return prove_block_w<2>(p, i, c, plan, setup, stored);
}
#ifdef AERIALSWING_ISA_DISPATCH
__attribute__((target("avx2"))) inline unsigned prove_block_avx2(const PrimitiveArrays& p,
                                                                 std::size_t i, int c,
                                                                 const block::Plan& plan,
                                                                 detail::SetupLanes& setup,
                                                                 unsigned& stored) {
  return prove_block_w<4>(p, i, c, plan, setup, stored);
}
// The same 4 lanes (256-bit vectors) with AVX-512VL enabled: twice the vector registers (32), so
// the block's ~30 live lane values no longer spill to the stack as they do with AVX2's 16
// (measured: full check 100 -> 83 ns per primitive; 8 lanes of 512 bits were slower than AVX2).
__attribute__((target("avx2,avx512f,avx512vl"))) inline unsigned prove_block_avx512vl(
    const PrimitiveArrays& p, std::size_t i, int c, const block::Plan& plan,
    detail::SetupLanes& setup, unsigned& stored) {
  return prove_block_w<4>(p, i, c, plan, setup, stored);
}
#endif

/// Which compiled version of the block path check_batch uses. kAuto: the best this CPU runs.
/// The others exist so that tests can run every version the CPU supports against the scalar path.
enum class BlockIsa : int { kAuto = 0, kBaseline = 1, kAvx2 = 2, kAvx512vl = 3 };

/// Whether this build and CPU can run `isa`.
inline bool block_isa_supported(BlockIsa isa) {
  if (isa == BlockIsa::kAuto || isa == BlockIsa::kBaseline) return true;
#ifdef AERIALSWING_ISA_DISPATCH
  __builtin_cpu_init();
  if (isa == BlockIsa::kAvx2) return __builtin_cpu_supports("avx2");
  if (isa == BlockIsa::kAvx512vl)
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
           __builtin_cpu_supports("avx512vl");
#endif
  return false;
}

/// The version kAuto picks on this CPU (the best one it runs).
inline BlockIsa block_isa_auto() {
  if (block_isa_supported(BlockIsa::kAvx512vl)) return BlockIsa::kAvx512vl;
  if (block_isa_supported(BlockIsa::kAvx2)) return BlockIsa::kAvx2;
  return BlockIsa::kBaseline;
}

/// The version for `isa` (kAuto: AVX-512VL, else AVX2, else baseline x86-64; an unsupported
/// request falls back to kAuto's choice — callers check block_isa_supported first).
inline ProveBlockFn prove_block_for_cpu(BlockIsa isa = BlockIsa::kAuto) {
  if (isa == BlockIsa::kBaseline) return prove_block_base;
  if (isa == BlockIsa::kAuto || !block_isa_supported(isa)) isa = block_isa_auto();
#ifdef AERIALSWING_ISA_DISPATCH
  if (isa == BlockIsa::kAvx512vl) return prove_block_avx512vl;
  if (isa == BlockIsa::kAvx2) return prove_block_avx2;
#endif
  return prove_block_base;
}

/// Check N primitives; status_out (N,) int8 codes of Status, witness_out (N,) times.
/// `fast_path`: prove as many as possible with the block path first (block.hpp); the others, and
/// all of them when false, go to check() one by one. Both give the same statuses and witnesses.
/// `exact_witness` false (the planner, which reads the statuses only): the statuses are the same,
/// but a lane the block finds certainly ACCELERATION or BODY_RATE (detail::SetupLanes::decided)
/// is not handed to check(), and its witness is the block's violation time, a time where that
/// limit is violated too but not always the one check() reports.
inline void check_batch(std::size_t n, const PrimitiveArrays& prims, const double (&gravity)[3],
                        const Limits& limits, std::int8_t* status_out, double* witness_out,
                        int threads, bool fast_path = true, BlockIsa isa = BlockIsa::kAuto,
                        bool exact_witness = true) {
  block::Plan plan = block::make_plan(gravity, limits);
  plan.decide = !exact_witness;
  const bool use_block = fast_path && plan.usable;
  const ProveBlockFn prove_block = prove_block_for_cpu(isa);
  parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
    const double nan = std::nan("");
    // Performance only (the results are the same either way): when the block path proves almost
    // nothing (limits it cannot decide at its depth, e.g. a keep-out sphere the trajectories end
    // next to), it is switched off for the rest of the chunk after a window of kProbeBlocks.
    constexpr int kProbeBlocks = 32;
    bool block_on = use_block;
    int window_blocks = 0, window_proven = 0;
    detail::SetupLanes setup;  // the block's set-up of the primitives it did not prove
    for (int k = 0; k < 3; ++k) setup.need_axis[k] = plan.need_axis[k];
    for (std::size_t i = b; i < e;) {
      const int count = static_cast<int>(std::min<std::size_t>(block::kBlock, e - i));
      unsigned stored = 0u;
      const unsigned proven = block_on ? prove_block(prims, i, count, plan, setup, stored) : 0u;
      if (block_on) {
        for (unsigned x = proven; x != 0; x &= x - 1) ++window_proven;
        if (++window_blocks == kProbeBlocks) {
          block_on = window_proven * 16 >= kProbeBlocks * block::kBlock;  // >= 1/16 proven
          window_blocks = window_proven = 0;
        }
      }
      for (int l = 0; l < count; ++l, ++i) {
        if (proven >> l & 1u) {
          status_out[i] = static_cast<std::int8_t>(Status::kFeasible);
          witness_out[i] = nan;
        } else if (plan.decide && (stored >> l & 1u) && setup.decided[l] != 0.0) {
          status_out[i] = static_cast<std::int8_t>(setup.decided[l]);
          witness_out[i] = setup.decided_witness[l];
        } else {
          // the block's set-up is check()'s, value for value: reuse it rather than recompute it
          const Primitive p = prims.get(i);
          const CheckResult r = stored >> l & 1u ? check_given(p, gravity, limits, setup, l)
                                                 : check(p, gravity, limits);
          status_out[i] = static_cast<std::int8_t>(r.status);
          witness_out[i] = r.witness;
        }
      }
    }
  });
}

/// check_batch under `main`, then a second chance: the primitives it rejects with status
/// `retry` are certified again under `second` (when not null), and that check's status and
/// witness replace the first (the planner's near-floor tier, planning/selection.py's
/// TieredLimits: a smaller acceleration box allows a lower floor). The retried rows are gathered
/// into a contiguous sub-batch, so the second check has the block path too; the statuses are
/// those of check_batch on that sub-batch.
inline void check_batch_tiered(std::size_t n, const PrimitiveArrays& prims,
                               const double (&gravity)[3], const Limits& main,
                               const Limits* second, std::int8_t retry, std::int8_t* status_out,
                               double* witness_out, int threads, bool exact_witness = true) {
  check_batch(n, prims, gravity, main, status_out, witness_out, threads, true, BlockIsa::kAuto,
              exact_witness);
  if (second == nullptr) return;
  std::vector<std::size_t> again;
  for (std::size_t i = 0; i < n; ++i)
    if (status_out[i] == retry) again.push_back(i);
  const std::size_t m = again.size();
  if (m == 0) return;
  // rows of the sub-batch: p0, v0, a0, alpha, beta, gamma (m, 3) each, then T (m)
  std::vector<double> rows(19 * m);
  const Vec3View* fields[6] = {&prims.p0, &prims.v0, &prims.a0,
                               &prims.alpha, &prims.beta, &prims.gamma};
  for (std::size_t j = 0; j < m; ++j) {
    for (int q = 0; q < 6; ++q) {
      const double* r = fields[q]->row(again[j]);
      for (int k = 0; k < 3; ++k) rows[3 * (q * m + j) + k] = r[k];
    }
    rows[18 * m + j] = prims.duration.at(again[j]);
  }
  PrimitiveArrays sub;
  Vec3View* out_fields[6] = {&sub.p0, &sub.v0, &sub.a0, &sub.alpha, &sub.beta, &sub.gamma};
  for (int q = 0; q < 6; ++q) *out_fields[q] = Vec3View{rows.data() + 3 * q * m, 3};
  sub.duration = ScalarView{rows.data() + 18 * m, 1};
  std::vector<std::int8_t> status(m);
  std::vector<double> witness(m);
  check_batch(m, sub, gravity, *second, status.data(), witness.data(), threads, true,
              BlockIsa::kAuto, exact_witness);
  for (std::size_t j = 0; j < m; ++j) {
    status_out[again[j]] = status[j];
    witness_out[again[j]] = witness[j];
  }
}

/// Sample N primitives at K times each: times (N, K) row-major (row stride `time_stride`, 0 to
/// share one row of K times). Outputs (N, K, 3) contiguous; any output pointer may be null.
inline void sample_batch(std::size_t n, const PrimitiveArrays& prims, const double* times,
                         std::size_t k_times, std::size_t time_stride, double* pos, double* vel,
                         double* acc, double* jerk, double* snap, int threads) {
  parallel_for(n, threads, [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      const Primitive p = prims.get(i);
      for (std::size_t j = 0; j < k_times; ++j) {
        const State s = sample(p, times[i * time_stride + j]);
        const std::size_t o = 3 * (i * k_times + j);
        for (int k = 0; k < 3; ++k) {
          if (pos) pos[o + k] = s.position[k];
          if (vel) vel[o + k] = s.velocity[k];
          if (acc) acc[o + k] = s.acceleration[k];
          if (jerk) jerk[o + k] = s.jerk[k];
          if (snap) snap[o + k] = s.snap[k];
        }
      }
    }
  });
}

}  // namespace aerialswing
