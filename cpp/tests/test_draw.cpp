// C++ test of the planner's fused draw (candidates.hpp, draw_and_solve_range), run by ctest:
// any split of the candidates into ranges gives the unfused pipeline's values bit for bit —
// numpy's row-major (7, m) draw per chunk by plain stepping (no jump-ahead), the sampling loop
// over the whole chunk, solve_batch over the whole chunk — also when a degenerate hit attitude
// makes the positions NaN (solve_batch's free-end path), and without the positions output.
// Under ASan/UBSan: the block and chunk bookkeeping stays inside the buffers.
#include <aerialswing/candidates.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

using namespace aerialswing;

#include "expect.hpp"

static SamplingParams params(double gravity_z, double acceleration_max) {
  SamplingParams p{};
  const double d[3] = {0.98, 0.19, 0.0};
  const double norm = std::sqrt(d[0] * d[0] + d[1] * d[1]);
  for (int k = 0; k < 3; ++k) p.axis[k] = d[k] / norm;
  orthonormal_basis(p.axis, p.e1, p.e2);
  p.speed_lo = 0.2;
  p.speed_span = 4.3;
  p.cone_span = 1.0 - std::cos(0.5);
  p.acceleration_max = acceleration_max;
  p.average_lo = 0.3;
  p.average_span = 2.7;
  p.cos_yaw = std::cos(0.4);
  p.sin_yaw = std::sin(0.4);
  const double g[3] = {0.0, 0.0, gravity_z}, o[3] = {0.3, -0.8, 0.05}, n[3] = {1.0, 0.0, 0.0},
               ball[3] = {1.0, 1.0, 1.2}, start[3] = {0.1, -0.2, 1.5};
  for (int k = 0; k < 3; ++k) {
    p.gravity[k] = g[k];
    p.offset[k] = o[k];
    p.normal[k] = n[k];
    p.ball[k] = ball[k];
    p.start[k] = start[k];
  }
  p.path_stretch = 1.2;
  p.duration_lo = 0.8;
  p.duration_hi = 4.0;
  p.cos_tolerance = std::cos(0.2);
  return p;
}

struct Arrays {
  std::vector<double> position, velocity, acceleration, duration, alpha, beta, gamma, cost;
  std::vector<char> ok;  // bool storage without vector<bool>
  explicit Arrays(std::size_t n)
      : position(3 * n), velocity(3 * n), acceleration(3 * n), duration(n), alpha(3 * n),
        beta(3 * n), gamma(3 * n), cost(n), ok(n) {}
  DrawOutputs outputs() {
    return DrawOutputs{position.data(), velocity.data(), acceleration.data(), duration.data(),
                       reinterpret_cast<bool*>(ok.data()), alpha.data(), beta.data(),
                       gamma.data(), cost.data()};
  }
};

static bool bits_equal(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

static void compare(const char* what, double gravity_z, double acceleration_max,
                    std::size_t count) {
  const SamplingParams p = params(gravity_z, acceleration_max);
  const std::uint32_t words[2] = {0x9e3779b9u, 3u};
  const DrawSeed seed{words, 2};
  const double V[3] = {0.2, -0.1, 0.05}, A[3] = {0.0, 0.3, -0.2};
  // the unfused reference
  Arrays want(count);
  for (std::size_t a = 0; a < count; a += kDrawChunk) {
    const std::size_t m = count - a < kDrawChunk ? count - a : kDrawChunk;
    Pcg64 g = numpy_pcg64(words, 2, static_cast<std::uint32_t>(a / kDrawChunk));
    std::vector<double> u(7 * m);
    for (double& x : u) x = pcg64_double(g);  // row-major: row r = draws r·m … r·m + m − 1
    sample_candidates_range(p, u.data(), m, 0, m, want.position.data() + 3 * a,
                            want.velocity.data() + 3 * a, want.acceleration.data() + 3 * a,
                            want.duration.data() + a, reinterpret_cast<bool*>(want.ok.data()) + a);
  }
  solve_batch(count, Vec3View{p.start, 0}, Vec3View{V, 0}, Vec3View{A, 0},
              Vec3View{want.position.data(), 3}, Vec3View{want.velocity.data(), 3},
              Vec3View{want.acceleration.data(), 3}, ScalarView{want.duration.data(), 1},
              want.alpha.data(), want.beta.data(), want.gamma.data(), want.cost.data(), 1);
  // splits: whole, thread-like halves, ranges crossing block and chunk boundaries
  const std::vector<std::vector<std::size_t>> splits = {
      {0, count}, {0, count / 2, count}, {0, 1, 511, 513, 8191, 8193, 9000, count}};
  for (const auto& cuts : splits) {
    Arrays got(count);
    for (std::size_t c = 0; c + 1 < cuts.size(); ++c) {
      const std::size_t b = cuts[c] < count ? cuts[c] : count;
      const std::size_t e = cuts[c + 1] < count ? cuts[c + 1] : count;
      if (b < e) draw_and_solve_range(p, seed, count, V, A, b, e, got.outputs());
    }
    EXPECT(bits_equal(got.position, want.position) && bits_equal(got.velocity, want.velocity) &&
               bits_equal(got.acceleration, want.acceleration) &&
               bits_equal(got.duration, want.duration) && got.ok == want.ok,
           "%s, %zu cuts: hit states differ from the unfused draw", what, cuts.size());
    EXPECT(bits_equal(got.alpha, want.alpha) && bits_equal(got.beta, want.beta) &&
               bits_equal(got.gamma, want.gamma) && bits_equal(got.cost, want.cost),
           "%s, %zu cuts: primitives differ from solve_batch", what, cuts.size());
  }
  // without the positions (a block-local buffer): everything else the same
  Arrays got(count);
  DrawOutputs out = got.outputs();
  out.position = nullptr;
  draw_and_solve_range(p, seed, count, V, A, 0, count / 3, out);
  draw_and_solve_range(p, seed, count, V, A, count / 3, count, out);
  EXPECT(bits_equal(got.velocity, want.velocity) &&
             bits_equal(got.acceleration, want.acceleration) &&
             bits_equal(got.duration, want.duration) && got.ok == want.ok &&
             bits_equal(got.alpha, want.alpha) && bits_equal(got.beta, want.beta) &&
             bits_equal(got.gamma, want.gamma) && bits_equal(got.cost, want.cost),
         "%s: without positions, the outputs differ", what);
}

int main() {
  compare("regular", -9.81, 2.0, 2 * kDrawChunk + 700);
  // gravity 0 and no acceleration: a = g, no thrust direction, NaN positions everywhere
  compare("degenerate", 0.0, 0.0, kDrawChunk + 9);
  {
    const SamplingParams p = params(0.0, 0.0);
    const HitCandidate h = hit_candidate(p, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5);
    EXPECT(std::isnan(h.position[0]), "the degenerate case should give NaN positions");
  }
  return test_result("test_draw: all passed");
}
