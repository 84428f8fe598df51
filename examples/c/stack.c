/*
 * stack.c: measures how much stack libdao uses, and checks that a copied context works.
 *
 *   stack SCENARIO.dao [MAX_BYTES]
 *
 * Runs dao_init, dao_load, dao_evaluate, one step of a live mission (dao_mission_start,
 * dao_mission_replan for 3 iterations, dao_mission_assimilate with a reading from every vehicle,
 * dao_mission_end) and dao_plan (at most 20 iterations) on a thread whose
 * stack is a buffer this program painted with a pattern, then counts the bytes of the buffer
 * that are no longer the pattern: the deepest the stack went (the thread's own start-up
 * included, so the figure is an upper bound for the library). Exit 1 if it exceeds MAX_BYTES
 * (default 65536).
 *
 * Then copies the context byte for byte (memcpy) into a second buffer, frees the first, and
 * checks that the copy gives the same plan, the same evaluation and plans again to the same
 * bits: a context holds no pointer into itself.
 *
 * Build: gcc -std=c11 -O2 -Idao-ffi/include examples/c/stack.c libdao.a -lpthread -lm -o stack
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dao.h"

/* The painted stack: 1 MiB, far more than the library needs. */
#define STACK_BYTES (1u << 20)
#define PAINT 0xA5

typedef struct {
  const uint8_t *bytes;
  size_t len;
  void *ctx;
  float *u, *grad; /* DAO_MAX_VEHICLES x DAO_MAX_STEPS x DAO_CONTROL_COMPONENTS each */
  float *maps;     /* the mission's estimate, variance and a reading: 3 x the grid's cells */
  size_t n;
  DaoResult result;
  DaoCost cost;
  DaoStatus status;
} Job;

static bool never(void *user) {
  (void)user;
  return false;
}

static DaoPlanOptions options(void) {
  DaoPlanOptions o = {.max_iterations = 20, .lbfgs_pairs = 0};
  return o;
}

/* One step of a live mission, every vehicle reading the same made-up values. */
static DaoStatus mission_step(Job *job) {
  DaoGrid grid;
  size_t vehicles, steps;
  DaoStatus s;
  if ((s = dao_grid(job->ctx, &grid)) != DAO_STATUS_OK || (s = dao_shape(job->ctx, &vehicles, &steps)) != DAO_STATUS_OK)
    return s;
  size_t cells = grid.nx * grid.ny;
  job->maps = calloc(3 * cells, sizeof *job->maps);
  if (!job->maps) return DAO_STATUS_OTHER;
  DaoMissionOptions m = {.steps = 4, .replan_every = 4, .verification = 0};
  DaoPlanOptions o = {.max_iterations = 3, .lbfgs_pairs = 0};
  DaoReading r[DAO_MAX_VEHICLES];
  for (size_t v = 0; v < vehicles && v < DAO_MAX_VEHICLES; v++) {
    r[v] = (DaoReading){.kind = DAO_SENSOR_VEHICLE, .index = (uint32_t)v, .values = job->maps + 2 * cells, .len = cells};
  }
  if ((s = dao_mission_start(job->ctx, &m, job->maps, job->maps + cells, cells)) != DAO_STATUS_OK ||
      (s = dao_mission_replan(job->ctx, &o, never, NULL, NULL)) != DAO_STATUS_OK ||
      (s = dao_mission_assimilate(job->ctx, 1, NULL, 0, r, vehicles)) != DAO_STATUS_OK)
    return s;
  return dao_mission_end(job->ctx);
}

/* Everything the library does for a vehicle, on the painted stack. */
static void *run(void *arg) {
  Job *job = arg;
  DaoPlanOptions o = options();
  if ((job->status = dao_init(job->ctx, dao_context_size())) != DAO_STATUS_OK) return NULL;
  if ((job->status = dao_load(job->ctx, job->bytes, job->len)) != DAO_STATUS_OK) return NULL;
  if ((job->status = dao_initial_controls(job->ctx, job->u, job->n)) != DAO_STATUS_OK) return NULL;
  job->status = dao_evaluate(job->ctx, job->u, job->n, job->grad, job->n, &job->cost);
  if (job->status != DAO_STATUS_OK) return NULL;
  if ((job->status = mission_step(job)) != DAO_STATUS_OK) return NULL;
  job->status = dao_plan(job->ctx, NULL, 0, &o, never, NULL, &job->result);
  return NULL;
}

static uint8_t *read_file(const char *path, size_t *len) {
  FILE *f = fopen(path, "rb");
  if (!f) return NULL;
  fseek(f, 0, SEEK_END);
  long n = ftell(f);
  rewind(f);
  uint8_t *b = malloc(n > 0 ? (size_t)n : 1);
  if (!b || fread(b, 1, (size_t)n, f) != (size_t)n) {
    fclose(f);
    free(b);
    return NULL;
  }
  fclose(f);
  *len = (size_t)n;
  return b;
}

static int same_result(const DaoResult *a, const DaoResult *b) {
  return a->j_final == b->j_final && a->j_initial == b->j_initial && a->iterations == b->iterations &&
         a->evaluations == b->evaluations && a->status == b->status;
}

static void *context_buffer(void) {
  size_t size = dao_context_size(), align = dao_context_align();
  if (size % align != 0) {
    fprintf(stderr, "stack: dao_context_size() %zu is not a multiple of dao_context_align() %zu\n", size, align);
    exit(1);
  }
  void *buf = aligned_alloc(align, size);
  if (!buf) exit(1);
  return buf;
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: stack SCENARIO.dao [MAX_BYTES]\n");
    return 2;
  }
  size_t limit = argc > 2 ? (size_t)strtoul(argv[2], NULL, 10) : 65536;
  Job job = {0};
  job.bytes = read_file(argv[1], &job.len);
  if (!job.bytes) {
    fprintf(stderr, "stack: cannot read %s\n", argv[1]);
    return 1;
  }
  job.ctx = context_buffer();
  job.n = (size_t)DAO_MAX_VEHICLES * DAO_MAX_STEPS * DAO_CONTROL_COMPONENTS;
  job.u = malloc(job.n * sizeof *job.u);
  job.grad = malloc(job.n * sizeof *job.grad);
  if (!job.u || !job.grad) return 1;

  uint8_t *stack = aligned_alloc(4096, STACK_BYTES);
  if (!stack) return 1;
  memset(stack, PAINT, STACK_BYTES);
  pthread_attr_t attr;
  pthread_t thread;
  if (pthread_attr_init(&attr) != 0 || pthread_attr_setstack(&attr, stack, STACK_BYTES) != 0 ||
      pthread_create(&thread, &attr, run, &job) != 0 || pthread_join(thread, NULL) != 0) {
    fprintf(stderr, "stack: cannot run the painted thread\n");
    return 1;
  }
  if (job.status != DAO_STATUS_OK) {
    char msg[DAO_ERROR_CAPACITY];
    dao_last_error(job.ctx, msg, sizeof msg);
    fprintf(stderr, "stack: %s: %s\n", dao_status_name(job.status), msg);
    return 1;
  }
  /* The stack grows down: the untouched pattern is at the low end. */
  size_t untouched = 0;
  while (untouched < STACK_BYTES && stack[untouched] == PAINT) untouched++;
  size_t used = STACK_BYTES - untouched;
  printf("stack: dao_init + dao_load + dao_evaluate + a mission step + dao_plan (%u iterations): stack high-water mark %zu bytes"
         " (limit %zu; B = %d, M = %d)\n",
         (unsigned)job.result.iterations, used, limit, DAO_LANES, DAO_LBFGS_PAIRS);

  /* The copy: moved byte for byte, the original freed. */
  void *copy = context_buffer();
  memcpy(copy, job.ctx, dao_context_size());
  DaoResult planned = job.result, read;
  free(job.ctx);
  DaoCost again;
  DaoPlanOptions o = options();
  if (dao_plan_result(copy, &read) != DAO_STATUS_OK || !same_result(&read, &planned) ||
      dao_evaluate(copy, job.u, job.n, NULL, 0, &again) != DAO_STATUS_OK || again.total != job.cost.total ||
      dao_plan(copy, NULL, 0, &o, never, NULL, &read) != DAO_STATUS_OK || !same_result(&read, &planned)) {
    fprintf(stderr, "stack: the copied context does not give the original's results\n");
    return 1;
  }
  printf("stack: a memcpy'd context (original freed) reads, evaluates and plans to the original's bits (J %.9g)\n",
         (double)read.j_final);
  free(copy);
  free(job.u);
  free(job.grad);
  free(job.maps);
  free(stack);
  free((void *)job.bytes);
  if (used > limit) {
    fprintf(stderr, "stack: %zu bytes exceed the limit of %zu\n", used, limit);
    return 1;
  }
  return 0;
}
