/*
 * Arrays a struct owns: freeing several at once (the body of every
 * destructor; free(NULL) is fine, so half-built objects too) and growing
 * one by doubling.
 */
#ifndef OM_CORE_MEM_H
#define OM_CORE_MEM_H

#include <errno.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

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

/*
 * Makes the array at *array (any T *, passed as &array) hold at least
 * `need` elements of `elem` bytes: its capacity *cap doubles from `first`
 * (when it is 0) until it does. 0, or -ENOMEM with the array as it was.
 */
static inline int
om_grow(void *array, size_t *cap, size_t need, size_t elem, size_t first)
{
	size_t n = *cap ? *cap : first;
	void *p, *q;

	if (need <= *cap)
		return 0;
	while (n < need)
		n *= 2;
	memcpy(&p, array, sizeof(p));
	q = realloc(p, n * elem);
	if (!q)
		return -ENOMEM;
	memcpy(array, &q, sizeof(q));
	*cap = n;
	return 0;
}

#endif
