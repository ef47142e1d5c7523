// Driver for the planner's check stage (bench/planner_check.py --dump FILE writes FILE): one
// check_batch of the planner's batch, threads = 1, built like the extension; for callgrind counts,
// perf profiles and timing without Python.
//   g++ -std=c++17 -O3 -ffp-contract=off -Icpp/include bench/planner_check_driver.cpp -lpthread
//       -o /tmp/planner_check_driver
//   valgrind --tool=callgrind /tmp/planner_check_driver FILE MODE [status [REPEATS [OUT]]]
// MODE: scalar (fast_path = false), baseline, avx2 (valgrind runs no AVX-512), auto (the best this
// CPU runs), none (load only: subtract its count). `status`: exact_witness = false, the planner's
// mode (the same statuses; `exact` for exact_witness = true). REPEATS > 1: the check is run that
// many times and the minimum and median ns per candidate are printed too. OUT: the statuses
// (int8) and witnesses (float64) written there. Prints the statuses' checksum (the same for every
// mode).
#include <aerialswing/aerialswing.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

using namespace aerialswing;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s FILE scalar|baseline|avx2|auto|none [status|exact [REPEATS [OUT]]]\n",
                 argv[0]);
    return 2;
  }
  std::FILE* f = std::fopen(argv[1], "rb");
  if (!f) return 2;
  std::vector<double> all;
  double x;
  while (std::fread(&x, sizeof x, 1, f) == 1) all.push_back(x);
  std::fclose(f);
  const std::size_t n = static_cast<std::size_t>(all[0]);
  const std::size_t fixed = 1 + 12 + 10 * n + 3 + 6 + 6;
  if (all.size() < fixed + 2) return 2;
  const double* d = all.data() + 1;
  const double *p0 = d, *v0 = d + 3, *a0 = d + 6, *gv = d + 9;
  const double *al = d + 12, *be = al + 3 * n, *ga = be + 3 * n, *T = ga + 3 * n;
  const double* L = T + n;
  const std::size_t nh = static_cast<std::size_t>(L[15]);
  const double* H = L + 16;
  const std::size_t ns = static_cast<std::size_t>(H[4 * nh]);
  const double* S = H + 4 * nh + 1;
  if (all.size() != fixed + 2 + 4 * nh + 4 * ns) return 2;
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
  std::vector<HalfSpace> hs(nh);
  for (std::size_t h = 0; h < nh; ++h) hs[h] = HalfSpace{{H[4 * h], H[4 * h + 1], H[4 * h + 2]}, H[4 * h + 3]};
  std::vector<Sphere> sp(ns);
  for (std::size_t h = 0; h < ns; ++h) sp[h] = Sphere{{S[4 * h], S[4 * h + 1], S[4 * h + 2]}, S[4 * h + 3]};
  lim.halfspaces = hs.data();
  lim.n_halfspaces = static_cast<int>(nh);
  lim.spheres = sp.data();
  lim.n_spheres = static_cast<int>(ns);
  std::vector<std::int8_t> status(n);
  std::vector<double> witness(n);
  const char* mode = argv[2];
  if (std::strcmp(mode, "none") == 0) return 0;
  const bool fast = std::strcmp(mode, "scalar") != 0;
  const BlockIsa isa = std::strcmp(mode, "avx2") == 0       ? BlockIsa::kAvx2
                       : std::strcmp(mode, "auto") == 0     ? BlockIsa::kAuto
                                                            : BlockIsa::kBaseline;
  const bool exact_witness = !(argc > 3 && std::strcmp(argv[3], "status") == 0);
  const int repeats = argc > 4 ? std::atoi(argv[4]) : 1;
  std::vector<double> ns_per;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    check_batch(n, P, g, lim, status.data(), witness.data(), 1, fast, isa, exact_witness);
    const auto t1 = std::chrono::steady_clock::now();
    ns_per.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / static_cast<double>(n));
  }
  long sum = 0;
  for (std::size_t i = 0; i < n; ++i) sum += status[i] * static_cast<long>(i % 7 + 1);
  std::printf("%ld\n", sum);
  if (repeats > 1) {
    std::sort(ns_per.begin(), ns_per.end());
    std::printf("min %.1f median %.1f ns per candidate\n", ns_per[0], ns_per[ns_per.size() / 2]);
  }
  if (argc > 5) {
    std::FILE* o = std::fopen(argv[5], "wb");
    if (!o) return 2;
    std::fwrite(status.data(), 1, n, o);
    std::fwrite(witness.data(), sizeof(double), n, o);
    std::fclose(o);
  }
  return 0;
}
