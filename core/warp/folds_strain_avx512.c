/*
 * The folds' strain pass built for avx512 (folds_strain.h): the portable
 * source, vectorised by the compiler with this library's flags.
 */
#include "config.h"

#include "folds_strain.h"

void
om__folds_strain_avx512(const struct om__strain *s)
{
	om__strain_all(s);
}
