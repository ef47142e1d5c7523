// Plan candidate primitives from hover toward a target, check them with certified feasibility,
// and print the cheapest feasible one. Plain C++17: no Python involved.
#include <aerialswing/aerialswing.hpp>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

int main() {
  using namespace aerialswing;
  const std::size_t n = 2000;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uv(-2.0, 2.0), ut(0.5, 3.0);

  const double p0[3] = {0.0, 0.0, 1.0}, zero[3] = {0.0, 0.0, 0.0};
  const double target[3] = {3.0, 1.0, 1.5};
  const double free_[3] = {std::nan(""), std::nan(""), std::nan("")};  // NaN: free end value
  const double gravity[3] = {0.0, 0.0, -9.81};

  HalfSpace floor{{0.0, 0.0, 1.0}, 0.0};  // z > 0
  Sphere pole{{1.5, 0.5, 1.2}, 0.3};      // keep 0.3 m away from this point
  Limits limits;
  limits.check_thrust = true;
  limits.thrust_min = 5.0;
  limits.thrust_max = 30.0;
  limits.check_body_rate = true;
  limits.body_rate_max = 20.0;
  limits.halfspaces = &floor;
  limits.n_halfspaces = 1;
  limits.spheres = &pole;
  limits.n_spheres = 1;

  // Candidates: random end velocity and duration, free end acceleration.
  std::vector<double> vf(3 * n), T(n);
  for (double& v : vf) v = uv(rng);
  for (double& t : T) t = ut(rng);
  std::vector<double> alpha(3 * n), beta(3 * n), gamma(3 * n), cost(n), witness(n);
  std::vector<std::int8_t> status(n);
  solve_batch(n, Vec3View{p0, 0}, Vec3View{zero, 0}, Vec3View{zero, 0}, Vec3View{target, 0},
              Vec3View{vf.data(), 3}, Vec3View{free_, 0}, ScalarView{T.data(), 1}, alpha.data(),
              beta.data(), gamma.data(), cost.data(), /*threads=*/0);
  PrimitiveArrays prims;
  prims.p0 = Vec3View{p0, 0};
  prims.v0 = Vec3View{zero, 0};
  prims.a0 = Vec3View{zero, 0};
  prims.alpha = Vec3View{alpha.data(), 3};
  prims.beta = Vec3View{beta.data(), 3};
  prims.gamma = Vec3View{gamma.data(), 3};
  prims.duration = ScalarView{T.data(), 1};
  check_batch(n, prims, gravity, limits, status.data(), witness.data(), /*threads=*/0);

  std::size_t best = n, feasible = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (status[i] != static_cast<std::int8_t>(Status::kFeasible)) continue;
    ++feasible;
    if (best == n || cost[i] < cost[best]) best = i;
  }
  std::printf("%zu of %zu candidates feasible\n", feasible, n);
  if (best == n) return 1;
  const Primitive p = prims.get(best);
  const State end = sample(p, p.duration);
  std::printf("cheapest: T = %.3f s, cost = %.4g, end position (%.3f, %.3f, %.3f)\n", p.duration,
              cost[best], end.position[0], end.position[1], end.position[2]);
  const CheckResult again = check(p, gravity, limits);
  return again.status == Status::kFeasible ? 0 : 1;
}
