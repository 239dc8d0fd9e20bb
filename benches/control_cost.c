/* Calls each law's update of niasa-control's C ABI on a settling-like record (benches/
 * bench_control_cost.sh counts the instructions per call under callgrind).
 *
 * Usage: control_cost N. The record: the reference at 1 mm (in counts for the _counts forms),
 * the reading 40 counts off and decaying, with ±2 counts of noise, so NIASA's Dahl model moves
 * (one exp) at nearly every sample. */
#include <stdio.h>
#include <stdlib.h>

#include "niasa_control.h"

#define RESOLUTION (4e-6 / 65536.0)

static uint64_t rng = 88172645463325252u;

static int64_t reading(int64_t k, int64_t ref) {
  rng ^= rng << 13;
  rng ^= rng >> 7;
  rng ^= rng << 17;
  int64_t noise = (int64_t)(rng % 5) - 2;
  return ref - (40 * 4000) / (4000 + k) + noise;
}

int main(int argc, char **argv) {
  int64_t n = argc > 1 ? atoll(argv[1]) : 100000;
  NiasaPidGains g = {3.2e5, 1.1e7, 540.0, 2100.0, 12.5, 2.35};
  NiasaLoop lp = {1.0 / 8000.0, 12.0, RESOLUTION};
  const int64_t ref = (int64_t)(1e-3 / RESOLUTION);
  const double ref_m = (double)ref * RESOLUTION;
  double sink = 0.0;

  niasa_pid_f64_params p64;
  niasa_pid_f64_state s64;
  niasa_pid_f32_params p32;
  niasa_pid_f32_state s32;
  niasa_niasa_f64_params n64;
  niasa_niasa_f64_state t64;
  niasa_niasa_f32_params n32;
  niasa_niasa_f32_state t32;
  if (niasa_pid_f64_init(&p64, &g, &lp) || niasa_pid_f32_init(&p32, &g, &lp) ||
      niasa_niasa_f64_init(&n64, &g, &lp, 0.01, 8.66e6, 0.64, 1.0) ||
      niasa_niasa_f32_init(&n32, &g, &lp, 0.01, 8.66e6, 0.64, 1.0))
    return 1;
  niasa_pid_f64_reset(&p64, &s64, ref_m, ref, 0.0, 0.0);
  niasa_pid_f32_reset_counts(&p32, &s32, ref, ref, 0.0f, 0.0f);
  niasa_niasa_f64_reset(&n64, &t64, ref_m, ref, 0.0, 0.0);
  niasa_niasa_f32_reset_counts(&n32, &t32, ref, ref, 0.0f, 0.0f);
  for (int64_t k = 0; k < n; k++) {
    int64_t c = reading(k, ref);
    sink += niasa_pid_f64_update(&p64, &s64, ref_m, c, 0.0, 0.0);
    sink += niasa_pid_f32_update_counts(&p32, &s32, ref, c, 0.0f, 0.0f);
    sink += niasa_niasa_f64_update(&n64, &t64, ref_m, c, 0.0, 0.0);
    sink += niasa_niasa_f32_update_counts(&n32, &t32, ref, c, 0.0f, 0.0f);
  }
  printf("%g\n", sink);
  return 0;
}
