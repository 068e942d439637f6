#include "parallel.h"

#include <pthread.h>

void hc_parallel(void *(*fn)(void *), void *jobs, size_t size, int n) {
  n = n < 1 ? 1 : (n > HC_PARALLEL_MAX ? HC_PARALLEL_MAX : n);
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
