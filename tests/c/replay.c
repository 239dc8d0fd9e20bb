/* Replays a recorded measured-position sequence through one law of niasa-control's C ABI.
 *
 * Usage: replay INPUT OUTPUT [PARAMS]. INPUT (written by tests/test_embedded.py), every double as the
 * hexadecimal bits of its IEEE-754 binary64 value:
 *   law                                   pid | niasa | disturbance_observer | dither |
 *                                         friction_observer | friction_feedforward |
 *                                         variable_gain | npid | higs | reset_pid | impulsive
 *   kp ki kd derivative_cutoff kvff kaff  SI gains (cutoff 0: unfiltered)
 *   period force_limit resolution         the loop
 *   nargs arg...                          the law's own parameters, in the _init order (the
 *                                         friction observer's: n, n stiffnesses, n slip
 *                                         forces, gain; friction feedforward's: model, drive,
 *                                         then the model's _init_<model> arguments: 0 Dahl
 *                                         sigma fc shape, 1 Maxwell-slip n, n stiffnesses, n
 *                                         slip forces, 2 LuGre sigma0 sigma1 sigma2 fc fs vs,
 *                                         3 GMS as Maxwell-slip then sigma1 sigma2 vs
 *                                         fs_ratio attraction, 4 elastoplastic as LuGre
 *                                         then z_ba)
 *   reference_m counts integral friction_model   the start
 *   n
 *   n lines: reference_m counts reference_counts vff aff
 * OUTPUT: one line per sample, the f64 command (metre reference) as 16 hex digits and the f32
 * command (count reference) as 8 hex digits. PARAMS, if given: the f64 and the f32 parameter
 * structs as _init filled them, one line each of their bytes in hex (the coefficients a drive
 * would load; tests/qemu reads them). Exit status 1 on a bad file, 2 on a law error. Built as GNU C (`, ##__VA_ARGS__`). */
#include <inttypes.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "niasa_control.h"

typedef struct {
  double r, vff, aff;
  int64_t counts, ref_counts;
} sample;

static double bits(FILE *f) {
  uint64_t u;
  double d;
  if (fscanf(f, "%" SCNx64, &u) != 1) {
    fprintf(stderr, "replay: malformed input\n");
    exit(1);
  }
  memcpy(&d, &u, sizeof d);
  return d;
}

static int64_t integer(FILE *f) {
  int64_t i;
  if (fscanf(f, "%" SCNd64, &i) != 1) {
    fprintf(stderr, "replay: malformed input\n");
    exit(1);
  }
  return i;
}

static FILE *params_out;

/* Writes the `size` bytes at `p` to params_out as one line of hex (no-op without it). */
static void dump(const void *p, size_t size) {
  if (!params_out) return;
  const unsigned char *b = p;
  for (size_t i = 0; i < size; i++) fprintf(params_out, "%02x", b[i]);
  fputc('\n', params_out);
}

static void check(int rc, const char *what) {
  if (rc != 0) {
    fprintf(stderr, "replay: %s: invalid %s\n", what, niasa_control_parameter_name(rc));
    exit(2);
  }
}

/* Runs law LAW in precision SUF (type T) over the record into out_SUF, its parameters filled by
 * niasa_LAW_SUF_initINIT (INIT empty, or a model's `_<model>`); the variadic arguments are the
 * extra arguments of that init. The f64 run takes metre references, the f32 run counts.
 * (`, ##__VA_ARGS__` drops the comma when there are none: GCC and Clang.) */
#define RUN(LAW, INIT, SUF, T, UPDATE, REF, RESET, REF0, ...)                           \
  do {                                                                                    \
    niasa_##LAW##_##SUF##_params p;                                                       \
    niasa_##LAW##_##SUF##_state s;                                                        \
    check(niasa_##LAW##_##SUF##_init##INIT(&p, &gains, &lp, ##__VA_ARGS__),               \
          #LAW "_" #SUF "_init" #INIT);                                                   \
    dump(&p, sizeof p);                                                                   \
    check(niasa_##LAW##_##SUF##_##RESET(&p, &s, REF0, c0, (T)i0, (T)f0),                  \
          #LAW "_" #SUF "_reset");                                                        \
    for (int64_t k = 0; k < n; k++)                                                       \
      out_##SUF[k] = niasa_##LAW##_##SUF##_##UPDATE(&p, &s, REF, rec[k].counts,           \
                                                     (T)rec[k].vff, (T)rec[k].aff);       \
  } while (0)

#define BOTH_INIT(LAW, INIT, ...)                                                          \
  do {                                                                                         \
    RUN(LAW, INIT, f64, double, update, rec[k].r, reset, r0, ##__VA_ARGS__);                    \
    RUN(LAW, INIT, f32, float, update_counts, rec[k].ref_counts, reset_counts, rc0, ##__VA_ARGS__); \
  } while (0)

#define BOTH(LAW, ...) BOTH_INIT(LAW, , ##__VA_ARGS__)

int main(int argc, char **argv) {
  if (argc != 3 && argc != 4) {
    fprintf(stderr, "usage: replay INPUT OUTPUT [PARAMS]\n");
    return 1;
  }
  if (argc == 4 && !(params_out = fopen(argv[3], "w"))) {
    perror(argv[3]);
    return 1;
  }
  FILE *in = fopen(argv[1], "r");
  if (!in) {
    perror(argv[1]);
    return 1;
  }
  char law[32];
  if (fscanf(in, "%31s", law) != 1) return 1;
  NiasaPidGains gains;
  gains.kp = bits(in);
  gains.ki = bits(in);
  gains.kd = bits(in);
  gains.derivative_cutoff = bits(in);
  gains.kvff = bits(in);
  gains.kaff = bits(in);
  NiasaLoop lp;
  lp.period = bits(in);
  lp.force_limit = bits(in);
  lp.resolution = bits(in);
  int64_t nargs = integer(in);
  double a[80] = {0};
  if (nargs < 0 || nargs > 80) return 1;
  for (int64_t i = 0; i < nargs; i++) a[i] = bits(in);
  double r0 = bits(in);
  int64_t c0 = integer(in);
  int64_t rc0 = integer(in);
  double i0 = bits(in), f0 = bits(in);
  int64_t n = integer(in);
  if (n < 0) return 1;
  sample *rec = malloc((size_t)(n ? n : 1) * sizeof *rec);
  double *out_f64 = malloc((size_t)(n ? n : 1) * sizeof *out_f64);
  float *out_f32 = malloc((size_t)(n ? n : 1) * sizeof *out_f32);
  if (!rec || !out_f64 || !out_f32) return 1;
  for (int64_t k = 0; k < n; k++) {
    rec[k].r = bits(in);
    rec[k].counts = integer(in);
    rec[k].ref_counts = integer(in);
    rec[k].vff = bits(in);
    rec[k].aff = bits(in);
  }
  fclose(in);

  if (!strcmp(law, "pid"))
    BOTH(pid);
  else if (!strcmp(law, "niasa"))
    BOTH(niasa, a[0], a[1], a[2], a[3]);
  else if (!strcmp(law, "disturbance_observer"))
    BOTH(disturbance_observer, a[0], a[1], a[2], (uint32_t)a[3], a[4] != 0.0, (uint32_t)a[5]);
  else if (!strcmp(law, "dither"))
    BOTH(dither, a[0], a[1], a[2], a[3], a[4]);
  else if (!strcmp(law, "friction_observer") && a[0] >= 1 && 2 * a[0] + 2 <= nargs) {
    int m = (int)a[0];
    BOTH(friction_observer, &a[1], &a[1 + m], (uint32_t)m, a[1 + 2 * m]);
  } else if (!strcmp(law, "friction_feedforward") && nargs == 5 && a[0] == 0) {
    BOTH_INIT(friction_feedforward, _dahl, (uint32_t)a[1], a[2], a[3], a[4]);
  } else if (!strcmp(law, "friction_feedforward") && nargs >= 3 && a[0] == 1 && a[2] >= 1 &&
             a[2] <= 32 && 2 * a[2] + 3 == nargs) {
    int m = (int)a[2];
    BOTH_INIT(friction_feedforward, _maxwell_slip, (uint32_t)a[1], &a[3], &a[3 + m], (uint32_t)m);
  } else if (!strcmp(law, "friction_feedforward") && nargs == 8 && a[0] == 2) {
    BOTH_INIT(friction_feedforward, _lugre, (uint32_t)a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
  } else if (!strcmp(law, "friction_feedforward") && nargs == 9 && a[0] == 4) {
    BOTH_INIT(friction_feedforward, _elastoplastic, (uint32_t)a[1], a[2], a[3], a[4], a[5], a[6],
              a[7], a[8]);
  } else if (!strcmp(law, "friction_feedforward") && nargs >= 3 && a[0] == 3 && a[2] >= 1 &&
             a[2] <= 32 && 2 * a[2] + 8 == nargs) {
    int m = (int)a[2];
    double *r = &a[3 + 2 * m];
    BOTH_INIT(friction_feedforward, _gms, (uint32_t)a[1], &a[3], &a[3 + m], (uint32_t)m, r[0], r[1],
              r[2], r[3], r[4]);
  } else if (!strcmp(law, "variable_gain"))
    BOTH(variable_gain, a[0], a[1]);
  else if (!strcmp(law, "npid"))
    BOTH(npid, a[0], a[1]);
  else if (!strcmp(law, "higs"))
    BOTH(higs, a[0], a[1], a[2]);
  else if (!strcmp(law, "reset_pid"))
    BOTH(reset_pid, a[0], (uint32_t)a[1], a[2], a[3]);
  else if (!strcmp(law, "impulsive"))
    BOTH(impulsive, a[0], a[1], a[2], a[3]);
  else {
    fprintf(stderr, "replay: unknown law %s\n", law);
    return 1;
  }

  FILE *out = fopen(argv[2], "w");
  if (!out) {
    perror(argv[2]);
    return 1;
  }
  for (int64_t k = 0; k < n; k++) {
    uint64_t u;
    uint32_t v;
    memcpy(&u, &out_f64[k], sizeof u);
    memcpy(&v, &out_f32[k], sizeof v);
    fprintf(out, "%016" PRIx64 " %08" PRIx32 "\n", u, v);
  }
  if (params_out && fclose(params_out) != 0) return 1;
  return fclose(out) == 0 ? 0 : 1;
}
