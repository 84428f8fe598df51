/*
 * mission.c: the live loop from C through libdao.a (dao-ffi), as a ground station or a companion
 * computer runs it: replan when due, send the next controls, take the vehicles' fixes and their
 * sensors' readings, assimilate, repeat.
 *
 *   mission SCENARIO.dao LOG.txt [--steps T] [--replan-every M] [--max-iters N] [--lose V@S]
 *
 * The "vehicles" here are simulated in a few lines so that the example runs alone: each flies
 * its control, and its GPS fix is where the plan's next waypoint says plus a small deterministic
 * drift; each camera reads a made-up smooth field (a ripple) plus a small deterministic error.
 * A real station would pass what the autopilot and the sensors report instead; nothing else in
 * the loop changes. --lose V@S reports vehicle V lost before step S (the others replan).
 *
 * LOG.txt has one line per step, floats as f32 IEEE bits then %.9g:
 *
 *   step <s> replanned <0|1> j <hex> <value> weighted_variance <hex> <value>
 *   u <vehicle> <hex u_x> <hex u_y>           the controls flown at step s (NaN: lost)
 *
 * and a last line `over <steps>`. A summary goes to stdout; errors (with the library's message,
 * which names the argument and field) to stderr, exit 1.
 *
 * Build (from the repository root, after `cargo build --release` in dao-ffi/):
 *   gcc -std=c11 -O2 -Wall -Wextra -Werror -Idao-ffi/include examples/c/mission.c \
 *       $CARGO_TARGET_DIR/release/libdao.a -lm -o mission
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dao.h"

static uint32_t bits(float x) {
  uint32_t b;
  memcpy(&b, &x, sizeof b);
  return b;
}

/* Prints what went wrong (the library's message names the field) and exits. */
static void check(const dao_context *ctx, const char *what, DaoStatus s) {
  if (s == DAO_STATUS_OK) return;
  char msg[DAO_ERROR_CAPACITY];
  dao_last_error(ctx, msg, sizeof msg);
  fprintf(stderr, "mission: %s failed: %s: %s\n", what, dao_status_name(s), msg);
  exit(1);
}

static void *allocate(size_t n, size_t size) {
  void *p = calloc(n ? n : 1, size);
  if (!p) {
    fprintf(stderr, "mission: out of memory\n");
    exit(1);
  }
  return p;
}

/* The whole file, malloc'd; it must outlive the context's use of it (dao_load borrows it). */
static uint8_t *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) {
    fprintf(stderr, "mission: cannot open %s\n", path);
    exit(1);
  }
  size_t cap = 1 << 16, n = 0, got;
  uint8_t *buf = malloc(cap);
  while (buf && (got = fread(buf + n, 1, cap - n, f)) > 0) {
    n += got;
    if (n == cap) {
      cap *= 2;
      buf = realloc(buf, cap);
    }
  }
  if (!buf || ferror(f)) {
    fprintf(stderr, "mission: cannot read %s\n", path);
    exit(1);
  }
  fclose(f);
  *len = n;
  return buf;
}

/* The made-up field the cameras see (field units). */
static float truth(float x, float y) { return sinf(0.07f * x) * cosf(0.05f * y); }

/* A small deterministic error in [-0.05, 0.05] for cell j of sensor v at step s. */
static float wobble(size_t s, size_t v, size_t j) {
  uint32_t h = (uint32_t)(s * 2654435761u) ^ (uint32_t)(v * 40503u) ^ (uint32_t)(j * 2246822519u);
  h ^= h >> 15;
  h *= 2246822519u;
  h ^= h >> 13;
  return ((float)(h & 0xffff) / 65535.0f - 0.5f) * 0.1f;
}

static unsigned long option(const char *flag, const char *value) {
  char *end;
  unsigned long n = strtoul(value, &end, 10);
  if (*value == '\0' || *end != '\0') {
    fprintf(stderr, "mission: %s: not a count: %s\n", flag, value);
    exit(2);
  }
  return n;
}

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: mission SCENARIO.dao LOG.txt [--steps T] [--replan-every M] [--max-iters N] [--lose V@S]\n");
    return 2;
  }
  DaoMissionOptions options = {.steps = 20, .replan_every = 5, .verification = 0};
  DaoPlanOptions plan = {.max_iterations = 5, .lbfgs_pairs = 0};
  long lose_vehicle = -1, lose_step = -1;
  for (int i = 3; i + 1 < argc; i += 2) {
    if (strcmp(argv[i], "--steps") == 0) {
      options.steps = (uint32_t)option(argv[i], argv[i + 1]);
    } else if (strcmp(argv[i], "--replan-every") == 0) {
      options.replan_every = (uint32_t)option(argv[i], argv[i + 1]);
    } else if (strcmp(argv[i], "--max-iters") == 0) {
      plan.max_iterations = (uint32_t)option(argv[i], argv[i + 1]);
    } else if (strcmp(argv[i], "--lose") == 0 && sscanf(argv[i + 1], "%ld@%ld", &lose_vehicle, &lose_step) == 2) {
      continue;
    } else {
      fprintf(stderr, "mission: unknown option or bad value: %s %s\n", argv[i], argv[i + 1]);
      return 2;
    }
  }

  size_t len;
  uint8_t *bytes = read_file(argv[1], &len);
  size_t size = dao_context_size(), align = dao_context_align();
  void *buf = aligned_alloc(align, (size + align - 1) / align * align);
  if (!buf) {
    fprintf(stderr, "mission: out of memory\n");
    return 1;
  }
  check(NULL, "dao_init", dao_init(buf, size));
  dao_context *ctx = buf;
  check(ctx, "dao_load", dao_load(ctx, bytes, len));

  size_t vehicles, steps;
  check(ctx, "dao_shape", dao_shape(ctx, &vehicles, &steps));
  DaoGrid grid;
  check(ctx, "dao_grid", dao_grid(ctx, &grid));
  size_t cells = grid.nx * grid.ny;

  /* The filter's storage, lent to the library for the mission's life. */
  float *estimate = allocate(cells, sizeof *estimate), *variance = allocate(cells, sizeof *variance);
  check(ctx, "dao_mission_start", dao_mission_start(ctx, &options, estimate, variance, cells));

  float *controls = allocate(vehicles * DAO_CONTROL_COMPONENTS, sizeof *controls);
  size_t waypoint_len = vehicles * (DAO_MAX_STEPS + 1) * DAO_WAYPOINT_COMPONENTS;
  float *waypoints = allocate(waypoint_len, sizeof *waypoints);
  float *values = allocate(vehicles * cells, sizeof *values);
  DaoFix *fixes = allocate(vehicles, sizeof *fixes);
  DaoReading *readings = allocate(vehicles, sizeof *readings);
  float *map = allocate(cells, sizeof *map);

  FILE *out = fopen(argv[2], "w");
  if (!out) {
    fprintf(stderr, "mission: cannot write %s\n", argv[2]);
    return 1;
  }
  float first = 0.0f, last = 0.0f;
  check(ctx, "dao_mission_weighted_variance", dao_mission_weighted_variance(ctx, &first));
  unsigned replans = 0;
  for (;;) {
    DaoMissionState state;
    check(ctx, "dao_mission_state", dao_mission_state(ctx, &state));
    if (state.over) break;
    if (lose_vehicle >= 0 && (long)state.step == lose_step) {
      check(ctx, "dao_mission_lose", dao_mission_lose(ctx, (uint32_t)lose_vehicle));
      check(ctx, "dao_mission_replan", dao_mission_replan(ctx, &plan, NULL, NULL, NULL));
      replans++;
    }
    DaoResult result = {0};
    int replanned = 0;
    if (state.replan_due) {
      check(ctx, "dao_mission_replan", dao_mission_replan(ctx, &plan, NULL, NULL, &result));
      replanned = 1;
      replans++;
    }
    /* What the autopilot gets: the next controls, and the waypoints of the rest of the plan. */
    check(ctx, "dao_mission_controls", dao_mission_controls(ctx, controls, vehicles * DAO_CONTROL_COMPONENTS));
    size_t points;
    check(ctx, "dao_mission_waypoints", dao_mission_waypoints(ctx, waypoints, waypoint_len, &points));

    /* The step happens: each vehicle reaches its next waypoint, give or take a drift, and its
     * camera reads the field around it. */
    size_t n = 0;
    for (size_t v = 0; v < vehicles; v++) {
      const float *next = waypoints + (v * points + 1) * DAO_WAYPOINT_COMPONENTS;
      if (isnan(next[0])) continue; /* lost */
      fixes[n] = (DaoFix){.vehicle = (uint32_t)v, .x = next[0] + 0.1f * wobble(state.step, v, 0),
                          .y = next[1] + 0.1f * wobble(state.step, v, 1)};
      float *y = values + v * cells;
      for (size_t j = 0; j < cells; j++) {
        float x0 = grid.origin_x + (float)(j % grid.nx) * grid.spacing_x;
        float y0 = grid.origin_y + (float)(j / grid.nx) * grid.spacing_y;
        y[j] = truth(x0, y0) + wobble(state.step, v, j);
      }
      readings[n] = (DaoReading){.kind = DAO_SENSOR_VEHICLE, .index = (uint32_t)v, .values = y, .len = cells};
      n++;
    }
    check(ctx, "dao_mission_assimilate", dao_mission_assimilate(ctx, state.step + 1, fixes, n, readings, n));
    check(ctx, "dao_mission_weighted_variance", dao_mission_weighted_variance(ctx, &last));
    fprintf(out, "step %u replanned %d j %08x %.9g weighted_variance %08x %.9g\n", (unsigned)state.step, replanned,
            (unsigned)bits(result.j_final), (double)result.j_final, (unsigned)bits(last), (double)last);
    for (size_t v = 0; v < vehicles; v++) {
      fprintf(out, "u %zu %08x %08x\n", v, (unsigned)bits(controls[2 * v]), (unsigned)bits(controls[2 * v + 1]));
    }
  }
  DaoMissionState state;
  check(ctx, "dao_mission_state", dao_mission_state(ctx, &state));
  fprintf(out, "over %u\n", (unsigned)state.step);
  fclose(out);

  /* The maps after the mission: how far the estimate is from the field the cameras saw. */
  check(ctx, "dao_mission_estimate", dao_mission_estimate(ctx, map, cells));
  double err = 0.0;
  for (size_t j = 0; j < cells; j++) {
    float x0 = grid.origin_x + (float)(j % grid.nx) * grid.spacing_x;
    float y0 = grid.origin_y + (float)(j / grid.nx) * grid.spacing_y;
    err += fabs((double)map[j] - (double)truth(x0, y0));
  }
  printf("mission: %u steps, %u replans, %zu vehicles flying at the end; weighted variance %.6g -> %.6g; mean |estimate - field| %.4g\n",
         (unsigned)state.step, replans, (size_t)state.vehicles_flying, (double)first, (double)last, err / (double)cells);
  check(ctx, "dao_mission_end", dao_mission_end(ctx));
  free(map);
  free(readings);
  free(fixes);
  free(values);
  free(waypoints);
  free(controls);
  free(variance);
  free(estimate);
  free(buf);
  free(bytes);
  return 0;
}
