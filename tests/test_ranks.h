/*
 * test_ranks.h -- ranks without MPI for the cmocka tests of distributed
 * studies: R threads play R ranks, joined by an in-process allgather (a
 * generation barrier and a shared buffer). The allgather checks what
 * MPI_Allgather would need -- every rank sends the same number of bytes in
 * the same call -- and gives up after 20 s instead of hanging, so a rank
 * left waiting (the lockstep hazard) is a test failure.
 *
 * Include after cmocka.h; needs pthread.h, errno.h, string.h, stdlib.h and
 * time.h. Initialise a world's mu and cv and set nranks before use.
 */
#ifndef SIDETRACK_TEST_RANKS_H
#define SIDETRACK_TEST_RANKS_H

typedef struct {
  pthread_mutex_t mu;
  pthread_cond_t cv;
  int nranks, arrived;
  unsigned long generation;
  size_t bytes; /* of the current call; a rank with another size is a lockstep bug */
  char *buf;    /* nranks x bytes */
  int mismatch, timeout;
  long calls; /* allgather calls completed (by rank 0) */
} world;

typedef struct {
  world *w;
  int rank;
} rank_ref;

/* Wait until every rank arrived (a generation barrier); -1 after 20 s. */
static int barrier(world *w) {
  unsigned long gen = w->generation;
  if (++w->arrived == w->nranks) {
    w->arrived = 0;
    w->generation++;
    pthread_cond_broadcast(&w->cv);
    return 0;
  }
  struct timespec until;
  clock_gettime(CLOCK_REALTIME, &until);
  until.tv_sec += 20;
  while (gen == w->generation && !w->timeout)
    if (pthread_cond_timedwait(&w->cv, &w->mu, &until) == ETIMEDOUT) {
      w->timeout = 1;
      pthread_cond_broadcast(&w->cv);
    }
  return w->timeout ? -1 : 0;
}

static int fake_allgather(void *ud, const void *send, size_t bytes, void *recv) {
  rank_ref *rr = ud;
  world *w = rr->w;
  pthread_mutex_lock(&w->mu);
  if (w->arrived == 0) { /* the first of this call sizes it */
    w->bytes = bytes;
    free(w->buf);
    w->buf = malloc(bytes * (size_t)w->nranks + 1);
  } else if (bytes != w->bytes) {
    w->mismatch = 1;
  }
  int rc = -1;
  if (w->buf && bytes == w->bytes) {
    memcpy(w->buf + (size_t)rr->rank * bytes, send, bytes);
    rc = barrier(w); /* everyone has written */
    if (rc == 0) {
      memcpy(recv, w->buf, bytes * (size_t)w->nranks);
      if (rr->rank == 0) w->calls++;
      rc = barrier(w); /* everyone has read before the next call resizes */
    }
  }
  if (w->mismatch) rc = -1;
  pthread_mutex_unlock(&w->mu);
  return rc;
}

#endif
