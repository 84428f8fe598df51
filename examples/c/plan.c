/*
 * plan.c: plans a dao scenario from C through libdao.a (dao-ffi) and writes the plan.
 *
 *   plan SCENARIO.dao PLAN.txt [--max-iters N] [--seconds S]
 *
 * Reads the postcard scenario (as `dao-host preset ... -o SCENARIO.dao` writes it), lends the
 * library an aligned buffer for its context, plans under a wall-clock deadline (a callback that
 * compares CLOCK_MONOTONIC with start + S seconds, default 600) and writes PLAN.txt:
 *
 *   status <name>                      as dao-host plan's "status"
 *   iterations <n>
 *   evaluations <n>
 *   j_initial <hex bits> <value>       f32 IEEE bits, then %.9g
 *   j_final <hex bits> <value>
 *   trace <hex bits> <value>
 *   effort <hex bits> <value>
 *   u <vehicle> <step> <hex u_x> <hex u_y>         one line per vehicle and step
 *   w <vehicle> <step> <hex x> <hex y>             steps 0..K
 *
 * The bits are compared with `dao-host plan -o plan.json` by examples/c/compare.py. With
 * --max-iters N the iteration limit is N (as dao-host plan --max-iters N); otherwise the
 * scenario's. A summary goes to stdout; errors (with the library's message) to stderr, exit 1.
 *
 * Build (from the repository root, after `cargo build --release` in dao-ffi/):
 *   gcc -std=c11 -O2 -Wall -Wextra -Werror -Idao-ffi/include examples/c/plan.c \
 *       $CARGO_TARGET_DIR/release/libdao.a -lm -o plan
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "dao.h"

/* The deadline callback's state: when to stop, and how often the library asked. */
typedef struct {
  struct timespec deadline;
  unsigned long polls;
} Deadline;

static bool should_stop(void *user) {
  Deadline *d = user;
  struct timespec now;
  d->polls++;
  clock_gettime(CLOCK_MONOTONIC, &now);
  return now.tv_sec > d->deadline.tv_sec ||
         (now.tv_sec == d->deadline.tv_sec && now.tv_nsec >= d->deadline.tv_nsec);
}

static uint32_t bits(float x) {
  uint32_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}

/* Prints what went wrong (the library's message names the field) and exits. */
static void fail(const dao_context *ctx, const char *what, DaoStatus s) {
  char msg[DAO_ERROR_CAPACITY];
  dao_last_error(ctx, msg, sizeof msg);
  fprintf(stderr, "plan: %s failed: %s: %s\n", what, dao_status_name(s), msg);
  exit(1);
}

/* The whole file, malloc'd; it must outlive the context's use of it (dao_load borrows it). */
static uint8_t *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) {
    fprintf(stderr, "plan: cannot open %s: %s\n", path, strerror(errno));
    exit(1);
  }
  size_t cap = 1 << 16, n = 0;
  uint8_t *buf = malloc(cap);
  size_t got;
  while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
    n += got;
    if (n == cap) {
      cap *= 2;
      buf = realloc(buf, cap);
    }
  }
  if (!buf || ferror(f)) {
    fprintf(stderr, "plan: cannot read %s\n", path);
    exit(1);
  }
  fclose(f);
  *len = n;
  return buf;
}

static void number(FILE *out, const char *name, float x) {
  fprintf(out, "%s %08x %.9g\n", name, (unsigned)bits(x), (double)x);
}

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: plan SCENARIO.dao PLAN.txt [--max-iters N] [--seconds S]\n");
    return 2;
  }
  uint32_t max_iters = 0;
  double seconds = 600.0;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "--max-iters") == 0) {
      max_iters = (uint32_t)strtoul(argv[i + 1], NULL, 10);
    } else if (strcmp(argv[i], "--seconds") == 0) {
      seconds = strtod(argv[i + 1], NULL);
    } else {
      fprintf(stderr, "plan: unknown option %s\n", argv[i]);
      return 2;
    }
  }

  size_t len;
  uint8_t *bytes = read_file(argv[1], &len);

  /* The context: a buffer the library asks for, lent to it; freed by us at the end. */
  size_t size = dao_context_size(), align = dao_context_align();
  void *buf = aligned_alloc(align, (size + align - 1) / align * align);
  if (!buf) {
    fprintf(stderr, "plan: cannot allocate %zu bytes for the context\n", size);
    return 1;
  }
  DaoStatus s = dao_init(buf, size);
  if (s != DAO_STATUS_OK) fail(NULL, "dao_init", s);
  dao_context *ctx = buf;

  if ((s = dao_load(ctx, bytes, len)) != DAO_STATUS_OK) fail(ctx, "dao_load", s);
  size_t vehicles, steps;
  if ((s = dao_shape(ctx, &vehicles, &steps)) != DAO_STATUS_OK) fail(ctx, "dao_shape", s);

  Deadline deadline = {0};
  clock_gettime(CLOCK_MONOTONIC, &deadline.deadline);
  deadline.deadline.tv_sec += (time_t)seconds;
  deadline.deadline.tv_nsec += (long)((seconds - (double)(time_t)seconds) * 1e9);
  if (deadline.deadline.tv_nsec >= 1000000000L) {
    deadline.deadline.tv_sec++;
    deadline.deadline.tv_nsec -= 1000000000L;
  }
  DaoPlanOptions options = {.max_iterations = max_iters, .lbfgs_pairs = 0 /* all DAO_LBFGS_PAIRS */};
  DaoResult r;
  s = dao_plan(ctx, NULL, 0, &options, should_stop, &deadline, &r);
  if (s != DAO_STATUS_OK) fail(ctx, "dao_plan", s);

  size_t nu = vehicles * steps * DAO_CONTROL_COMPONENTS;
  size_t nw = vehicles * (steps + 1) * DAO_WAYPOINT_COMPONENTS;
  float *u = malloc(nu * sizeof *u), *w = malloc(nw * sizeof *w);
  if (!u || !w) return 1;
  if ((s = dao_plan_controls(ctx, u, nu)) != DAO_STATUS_OK) fail(ctx, "dao_plan_controls", s);
  if ((s = dao_plan_waypoints(ctx, w, nw)) != DAO_STATUS_OK) fail(ctx, "dao_plan_waypoints", s);

  FILE *out = fopen(argv[2], "w");
  if (!out) {
    fprintf(stderr, "plan: cannot write %s: %s\n", argv[2], strerror(errno));
    return 1;
  }
  fprintf(out, "status %s\niterations %u\nevaluations %u\n", dao_plan_status_name(r.status),
          (unsigned)r.iterations, (unsigned)r.evaluations);
  number(out, "j_initial", r.j_initial);
  number(out, "j_final", r.j_final);
  number(out, "trace", r.trace);
  number(out, "effort", r.effort);
  for (size_t v = 0; v < vehicles; v++) {
    for (size_t k = 0; k < steps; k++) {
      const float *e = u + (v * steps + k) * DAO_CONTROL_COMPONENTS;
      fprintf(out, "u %zu %zu %08x %08x\n", v, k, (unsigned)bits(e[0]), (unsigned)bits(e[1]));
    }
    for (size_t k = 0; k <= steps; k++) {
      const float *e = w + (v * (steps + 1) + k) * DAO_WAYPOINT_COMPONENTS;
      fprintf(out, "w %zu %zu %08x %08x\n", v, k, (unsigned)bits(e[0]), (unsigned)bits(e[1]));
    }
  }
  if (fclose(out) != 0) {
    fprintf(stderr, "plan: cannot write %s\n", argv[2]);
    return 1;
  }

  printf("plan: %s: %zu vehicles, %zu steps, context %zu bytes (B = %d, M = %d, f32)\n", argv[1], vehicles,
         steps, size, DAO_LANES, DAO_LBFGS_PAIRS);
  printf("plan: %s after %u iterations, %u evaluations, %lu deadline polls: J %.9g -> %.9g\n",
         dao_plan_status_name(r.status), (unsigned)r.iterations, (unsigned)r.evaluations, deadline.polls,
         (double)r.j_initial, (double)r.j_final);
  printf("plan: wrote %s\n", argv[2]);

  free(u);
  free(w);
  free(buf); /* the context is gone: nothing more borrows the bytes */
  free(bytes);
  return 0;
}
