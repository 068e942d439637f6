#include "parallel.h"

#include <pthread.h>
#include <stdatomic.h>

void hc_parallel(void *(*fn)(void *), void *jobs, size_t size, int n) {
  n = hc_threads_clamp(n, HC_PARALLEL_MAX);
  pthread_t tid[HC_PARALLEL_MAX];
  int started[HC_PARALLEL_MAX] = {0};
  char *p = jobs;
  for (int i = 1; i < n; i++)
    started[i] = pthread_create(&tid[i], NULL, fn, p + (size_t)i * size) == 0;
  fn(p);
  for (int i = 1; i < n; i++) {
    if (started[i])
      pthread_join(tid[i], NULL);
    else
      fn(p + (size_t)i * size);
  }
}

typedef struct rows_ctx {
  void (*fn)(void *, int);
  void *ctx;
  int n;
  atomic_int next;
} rows_ctx;

static void *rows_worker(void *arg) {
  rows_ctx *c = arg;
  for (int y; (y = atomic_fetch_add(&c->next, 1)) < c->n;)
    c->fn(c->ctx, y);
  return NULL;
}

void hc_parallel_rows(int threads, int n, void (*fn)(void *ctx, int row),
                      void *ctx) {
  rows_ctx c = {fn, ctx, n, 0};
  pthread_t th[HC_PARALLEL_MAX - 1];
  int extra = hc_threads_clamp(threads, HC_PARALLEL_MAX) - 1;
  int started = 0;
  for (; started < extra; started++)
    if (pthread_create(&th[started], NULL, rows_worker, &c) != 0)
      break; /* fewer threads still finish the rows */
  rows_worker(&c);
  for (int i = 0; i < started; i++)
    pthread_join(th[i], NULL);
}
