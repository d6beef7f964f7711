/*
 * bigalloc.c -- sidetrack_malloc_big (sidetrack.h; the CLI uses it too): the big arrays of a study on
 * transparent huge pages, so that giving them back (at exit, after a
 * Ctrl-C) costs a page table walk over 2 MiB pages, not 4 KiB ones.
 */
#define _GNU_SOURCE
#include "base.h"

#include <stdint.h>
#include <stdlib.h>
#include <sys/mman.h>
#include <unistd.h>

void *sidetrack_malloc_big(size_t bytes) {
  void *p = malloc(bytes ? bytes : 1);
#ifdef MADV_HUGEPAGE
  if (p && bytes >= ((size_t)8 << 20)) {
    /* the page-aligned interior of the block; untouched yet, so the first
     * faults already take huge pages. Advice only: a kernel without THP
     * (or with it off) answers EINVAL and the array is as malloc made it */
    long ps = sysconf(_SC_PAGESIZE);
    uintptr_t page = ps > 0 ? (uintptr_t)ps : 4096, a = ((uintptr_t)p + page - 1) & ~(page - 1),
              e = ((uintptr_t)p + bytes) & ~(page - 1);
    if (e > a) (void)madvise((void *)a, e - a, MADV_HUGEPAGE);
  }
#endif
  return p;
}
