/*
 * Freeing several buffers at once: the body of every destructor that owns
 * a struct's arrays (free(NULL) is fine, so half-built objects too).
 */
#ifndef OM_CORE_MEM_H
#define OM_CORE_MEM_H

#include <stddef.h>
#include <stdlib.h>

/* free() of each of the n pointers. */
static inline void
om_free_n(void *const ptrs[], size_t n)
{
	for (size_t i = 0; i < n; i++)
		free(ptrs[i]);
}

/* OM_FREE_ALL(a->x, a->y, a): frees each, in order (the owner last). */
#define OM_FREE_ALL(...) \
	om_free_n((void *const[]){ __VA_ARGS__ }, \
		  sizeof((void *const[]){ __VA_ARGS__ }) / sizeof(void *))

#endif
