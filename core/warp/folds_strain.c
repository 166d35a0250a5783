/*
 * The folds' strain pass, portable (folds_strain.h): the reference the
 * AVX2 and AVX-512 builds of the same source are compared with.
 */
#include "config.h"

#include "folds_strain.h"

void
om__folds_strain_portable(const struct om__strain *s)
{
	om__strain_all(s);
}
