// Callgrind driver for the planner's check stage (bench/planner_check.py --dump FILE writes FILE):
// one check_batch of the planner's batch, threads = 1, built like the extension.
//   g++ -std=c++17 -O3 -ffp-contract=off -Icpp/include bench/planner_check_driver.cpp -lpthread
//       -o /tmp/planner_check_driver
//   valgrind --tool=callgrind /tmp/planner_check_driver FILE MODE [status]
// MODE: scalar (fast_path = false), baseline, avx2 (valgrind runs no AVX-512), none (load only:
// subtract its count). `status`: exact_witness = false, the planner's mode (the same statuses).
// Prints the statuses' checksum (the same for every mode).
#include <aerialswing/aerialswing.hpp>

#include <cstdio>
#include <cstring>
#include <vector>

using namespace aerialswing;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FILE scalar|baseline|avx2|none\n", argv[0]);
    return 2;
  }
  std::FILE* f = std::fopen(argv[1], "rb");
  if (!f) return 2;
  std::vector<double> all;
  double x;
  while (std::fread(&x, sizeof x, 1, f) == 1) all.push_back(x);
  std::fclose(f);
  const std::size_t n = static_cast<std::size_t>(all[0]);
  if (all.size() != 1 + 12 + 10 * n + 3 + 6 + 6 + 4 + 4) return 2;
  const double* d = all.data() + 1;
  const double *p0 = d, *v0 = d + 3, *a0 = d + 6, *gv = d + 9;
  const double *al = d + 12, *be = al + 3 * n, *ga = be + 3 * n, *T = ga + 3 * n;
  const double* L = T + n;
  PrimitiveArrays P;
  P.p0 = Vec3View{p0, 0};
  P.v0 = Vec3View{v0, 0};
  P.a0 = Vec3View{a0, 0};
  P.alpha = Vec3View{al, 3};
  P.beta = Vec3View{be, 3};
  P.gamma = Vec3View{ga, 3};
  P.duration = ScalarView{T, 1};
  const double g[3] = {gv[0], gv[1], gv[2]};
  Limits lim;
  lim.check_thrust = true;
  lim.thrust_min = L[0];
  lim.thrust_max = L[1];
  lim.check_body_rate = true;
  lim.body_rate_max = L[2];
  lim.check_velocity = lim.check_acceleration = true;
  for (int k = 0; k < 3; ++k) {
    lim.velocity_min[k] = L[3 + k];
    lim.velocity_max[k] = L[6 + k];
    lim.acceleration_min[k] = L[9 + k];
    lim.acceleration_max[k] = L[12 + k];
  }
  const HalfSpace hs{{L[15], L[16], L[17]}, L[18]};
  const Sphere sp{{L[19], L[20], L[21]}, L[22]};
  lim.halfspaces = &hs;
  lim.n_halfspaces = 1;
  lim.spheres = &sp;
  lim.n_spheres = 1;
  std::vector<std::int8_t> status(n);
  std::vector<double> witness(n);
  const char* mode = argv[2];
  if (std::strcmp(mode, "none") == 0) return 0;
  const bool fast = std::strcmp(mode, "scalar") != 0;
  const BlockIsa isa = std::strcmp(mode, "avx2") == 0 ? BlockIsa::kAvx2 : BlockIsa::kBaseline;
  const bool exact_witness = !(argc > 3 && std::strcmp(argv[3], "status") == 0);
  check_batch(n, P, g, lim, status.data(), witness.data(), 1, fast, isa, exact_witness);
  long sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += status[i] * static_cast<long>(i % 7 + 1);
  std::printf("%ld\n", sum);
  return 0;
}
