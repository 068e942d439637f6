#include "prefetch.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* One frame read ahead, with everything hc_frames_next says about it. */
typedef struct {
  hc_image img;
  char name[1024], path[4096];
  hc_error_note err; /* the read's failure, with the reader's message */
  int done;
} slot;

struct hc_prefetch {
  hc_frames *f;
  int depth, threaded;
  slot q[HC_PREFETCH_MAX]; /* a ring: head, count */
  int head, count;
  int stop;     /* the caller wants the reader gone */
  int finished; /* the reader has queued the end (no more reads) */
  pthread_t th;
  pthread_mutex_t mu;
  pthread_cond_t cv;
};

static void read_one(hc_frames *f, slot *s) {
  memset(&s->img, 0, sizeof s->img);
  s->done = 0;
  s->err.code = HC_OK;
  hc_note_keep(&s->err,
               hc_frames_next(f, &s->img, s->name, sizeof s->name, &s->done));
  snprintf(s->path, sizeof s->path, "%s", hc_frames_current(f));
}

/* The reader: fills the ring while there is room, outside the lock. Only
 * it adds, so the free slot it picks stays free while it reads. */
static void *reader(void *arg) {
  hc_prefetch *p = arg;
  static _Thread_local slot s; /* large; one per reader thread */
  pthread_mutex_lock(&p->mu);
  while (!p->stop && !p->finished) {
    if (p->count == p->depth) {
      pthread_cond_wait(&p->cv, &p->mu);
      continue;
    }
    int at = (p->head + p->count) % p->depth;
    pthread_mutex_unlock(&p->mu);
    read_one(p->f, &s);
    pthread_mutex_lock(&p->mu);
    p->q[at] = s;
    p->count++;
    p->finished = s.done;
    pthread_cond_broadcast(&p->cv);
  }
  pthread_mutex_unlock(&p->mu);
  return NULL;
}

hc_status hc_prefetch_start(hc_prefetch **out, hc_frames *f, int depth) {
  *out = NULL;
  if (depth < 1 || depth > HC_PREFETCH_MAX)
    return hc_fail(HC_E_INVAL, "prefetch depth %d (want 1..%d)", depth,
                   HC_PREFETCH_MAX);
  hc_prefetch *p = calloc(1, sizeof *p);
  if (!p)
    return hc_fail(HC_E_NOMEM, "frame prefetch");
  p->f = f;
  p->depth = depth;
  pthread_mutex_init(&p->mu, NULL);
  pthread_cond_init(&p->cv, NULL);
  p->threaded = pthread_create(&p->th, NULL, reader, p) == 0;
  *out = p;
  return HC_OK;
}

static hc_status hand_over(const slot *s, hc_image *img, char *name,
                           size_t name_len, char *path, size_t path_len,
                           int *done) {
  *img = s->img;
  snprintf(name, name_len, "%s", s->name);
  snprintf(path, path_len, "%s", s->path);
  *done = s->done;
  return hc_note_raise(&s->err);
}

hc_status hc_prefetch_next(hc_prefetch *p, hc_image *img, char *name,
                           size_t name_len, char *path, size_t path_len,
                           int *done) {
  static _Thread_local slot s;
  if (!p->threaded) {
    read_one(p->f, &s);
    return hand_over(&s, img, name, name_len, path, path_len, done);
  }
  pthread_mutex_lock(&p->mu);
  while (p->count == 0 && !p->finished)
    pthread_cond_wait(&p->cv, &p->mu);
  if (p->count == 0) { /* asked again after the end */
    pthread_mutex_unlock(&p->mu);
    memset(img, 0, sizeof *img);
    *done = 1;
    return HC_OK;
  }
  s = p->q[p->head];
  p->head = (p->head + 1) % p->depth;
  p->count--;
  pthread_cond_broadcast(&p->cv);
  pthread_mutex_unlock(&p->mu);
  return hand_over(&s, img, name, name_len, path, path_len, done);
}

void hc_prefetch_stop(hc_prefetch *p) {
  if (!p)
    return;
  if (p->threaded) {
    pthread_mutex_lock(&p->mu);
    p->stop = 1;
    pthread_cond_broadcast(&p->cv);
    pthread_mutex_unlock(&p->mu);
    pthread_join(p->th, NULL);
  }
  for (; p->count > 0; p->count--, p->head = (p->head + 1) % p->depth)
    hc_image_release(&p->q[p->head].img);
  pthread_mutex_destroy(&p->mu);
  pthread_cond_destroy(&p->cv);
  free(p);
}
