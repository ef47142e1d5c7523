// solve_batch's branch-free path (one start state, every end fixed) against the per-primitive
// solve(): the same bits, with blocks that mix fixed and free ends, any thread count.
#include <aerialswing/aerialswing.hpp>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "expect.hpp"

using namespace aerialswing;

int main() {
  const std::size_t n = 3000;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-3.0, 3.0), UT(0.3, 4.0);
  std::vector<double> pf(3 * n), vf(3 * n), af(3 * n), T(n);
  for (std::size_t i = 0; i < 3 * n; ++i) {
    pf[i] = U(rng);
    vf[i] = U(rng);
    af[i] = U(rng);
  }
  for (double& t : T) t = UT(rng);
  // a few free entries in one block only: that block takes the general loop
  vf[3 * 1500 + 1] = std::nan("");
  af[3 * 1700 + 2] = std::nan("");
  const double p0[3] = {0.1, -0.2, 1.5}, v0[3] = {0.3, 0.0, -0.1}, a0[3] = {0.0, 0.2, 0.1};
  for (int threads : {1, 2, 3}) {
    std::vector<double> al(3 * n), be(3 * n), ga(3 * n), co(n);
    solve_batch(n, Vec3View{p0, 0}, Vec3View{v0, 0}, Vec3View{a0, 0}, Vec3View{pf.data(), 3},
                Vec3View{vf.data(), 3}, Vec3View{af.data(), 3}, ScalarView{T.data(), 1},
                al.data(), be.data(), ga.data(), co.data(), threads);
    std::vector<double> al2(3 * n);
    solve_batch(n, Vec3View{p0, 0}, Vec3View{v0, 0}, Vec3View{a0, 0}, Vec3View{pf.data(), 3},
                Vec3View{vf.data(), 3}, Vec3View{af.data(), 3}, ScalarView{T.data(), 1},
                al2.data(), be.data(), ga.data(), nullptr, threads);
    for (std::size_t i = 0; i < n; ++i) {
      const double PF[3] = {pf[3 * i], pf[3 * i + 1], pf[3 * i + 2]};
      const double VF[3] = {vf[3 * i], vf[3 * i + 1], vf[3 * i + 2]};
      const double AF[3] = {af[3 * i], af[3 * i + 1], af[3 * i + 2]};
      const Primitive p = solve(p0, v0, a0, PF, VF, AF, T[i]);
      bool same = cost(p) == co[i];
      for (int k = 0; k < 3; ++k)
        same = same && p.alpha[k] == al[3 * i + k] && p.beta[k] == be[3 * i + k] &&
               p.gamma[k] == ga[3 * i + k] && al2[3 * i + k] == al[3 * i + k];
      if (!same) {
        ++failures;
        if (failures < 10) std::printf("FAIL threads %d row %zu\n", threads, i);
      }
    }
  }
  return test_result("solve_batch fixed path: same bits as solve()");
}
