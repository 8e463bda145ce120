// Delta tracking on nullscope's `step.json` scene, in one file of standard C++17.
//
//     c++ -O2 -std=c++17 -o delta_tracker delta_tracker.cpp
//     ./delta_tracker 100000 1 samples.csv        # walks, seed, output
//     nullscope check assets/scenes/step.json samples.csv
//
// It writes one row per walk, `distance,weight,event`, the form `nullscope check` reads.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

namespace {

// step.json: mu_t is piecewise linear through these (t, mu) points, plus a homogeneous 0.1; the
// albedo is 0.8 everywhere; the majorant is the constant 3.5; the ray has length 4.
constexpr double kPoints[][2] = {{0.0, 0.5}, {1.0, 0.5}, {1.0, 3.0},
                                 {2.5, 3.0}, {2.5, 0.2}, {4.0, 0.2}};
constexpr int kPointCount = sizeof(kPoints) / sizeof(kPoints[0]);
constexpr double kFog = 0.1;
constexpr double kAlbedo = 0.8;
constexpr double kSigmaMaj = 3.5;
constexpr double kLength = 4.0;

// mu_t(t): the piecewise-linear part (right-continuous at a jump) plus the fog.
double sigma_t(double t) {
  for (int i = 0; i + 1 < kPointCount; ++i) {
    const double t0 = kPoints[i][0], t1 = kPoints[i + 1][0];
    if (t0 <= t && t < t1) {
      const double mu0 = kPoints[i][1], mu1 = kPoints[i + 1][1];
      return mu0 + (mu1 - mu0) * (t - t0) / (t1 - t0) + kFog;
    }
  }
  return kPoints[kPointCount - 1][1] + kFog;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: %s WALKS SEED OUT.csv\n", argv[0]);
    return 2;
  }
  const long walks = std::strtol(argv[1], nullptr, 10);
  std::mt19937_64 rng(std::strtoull(argv[2], nullptr, 10));
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::FILE* out = std::fopen(argv[3], "w");
  if (walks <= 0 || out == nullptr) {
    std::fprintf(stderr, "bad walk count or output file\n");
    return 2;
  }
  std::fprintf(out, "distance,weight,event\n");
  for (long walk = 0; walk < walks; ++walk) {
    double t = 0.0;
    while (true) {
      t -= std::log(1.0 - uniform(rng)) / kSigmaMaj;
      if (t >= kLength) {
        std::fprintf(out, "%.17g,1,escape\n", kLength);
        break;
      }
      if (uniform(rng) * kSigmaMaj < sigma_t(t)) {
        const bool scatters = uniform(rng) < kAlbedo;
        std::fprintf(out, "%.17g,1,%s\n", t, scatters ? "scattering" : "absorption");
        break;
      }
    }
  }
  return std::fclose(out) == 0 ? 0 : 1;
}
