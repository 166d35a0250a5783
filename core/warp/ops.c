/*
 * The one table of the warp's kernels (kernels.h): which variant of each
 * operation a kernel choice and this CPU run. The CPU is asked with
 * __builtin_cpu_supports (and cpuid for F16C) at run time, never assumed
 * at build time: one binary runs everywhere.
 */
#include "config.h"

#include <errno.h>
#include <stdatomic.h>

#if defined(__x86_64__)
#include <cpuid.h>
#endif

#include "ops.h"
#include "psi.h"
#include "raster_first.h"
#include "raster_place.h"
#include "raster_ring.h"
#include "points_rest.h"
#include "solve.h"

enum {
	CPU_AVX2 = 1 << 0,
	CPU_FMA = 1 << 1,
	CPU_F16C = 1 << 2,
	CPU_AVX512 = 1 << 3,	/* F, BW, DQ, VL, and BMI2 */
};

static unsigned
probe(void)
{
	unsigned cpu = 0;
#if defined(__x86_64__)
	unsigned int a, b, c, d;

	cpu |= __builtin_cpu_supports("avx2") ? CPU_AVX2 : 0;
	cpu |= __builtin_cpu_supports("fma") ? CPU_FMA : 0;
	/* clang's __builtin_cpu_supports does not know "f16c": ask cpuid */
	cpu |= __get_cpuid(1, &a, &b, &c, &d) && (c & bit_F16C) ? CPU_F16C : 0;
	if (__builtin_cpu_supports("avx512f") &&
	    __builtin_cpu_supports("avx512bw") &&
	    __builtin_cpu_supports("avx512dq") &&
	    __builtin_cpu_supports("avx512vl") &&
	    __builtin_cpu_supports("bmi2"))
		cpu |= CPU_AVX512;
#endif
	return cpu;
}

static unsigned
cpu_flags(void)
{
	/* asked once: in a VM cpuid traps to the hypervisor (18 us a call
	 * here, measured; it was asked every frame); the answer cannot
	 * change, so racing first callers store the same value */
	static _Atomic int known = -1;
	int v = atomic_load_explicit(&known, memory_order_relaxed);

	if (v < 0) {
		v = (int)probe();
		atomic_store_explicit(&known, v, memory_order_relaxed);
	}
	return (unsigned)v;
}

/*
 * Widest first. A row serves a kernel at least as wide as its own on a
 * CPU with all of its flags; a NULL entry leaves the operation to the
 * rows below, so each operation takes the first row that has it. The
 * AVX-512 kernel widens the raster's per-vertex and first passes, the
 * folds' strain and om_synth_solve's product and rest only;
 * half-precision Psi needs F16C besides AVX2 and FMA.
 */
static const struct row {
	enum om_kernel kernel;
	unsigned cpu;
	struct om__warp_ops ops;
} table[] = {
#if defined(__x86_64__)
	{ OM_KERNEL_AVX512, CPU_AVX2 | CPU_FMA | CPU_AVX512, {
		.place = om__raster_place_avx512,
		.first = om__raster_first_avx512,
		.strain = om__folds_strain_avx512,
		.solve = om__solve_avx512,
		.rest = om__points_rest_avx512,
	} },
	{ OM_KERNEL_AVX2, CPU_AVX2 | CPU_FMA | CPU_F16C, {
		.psi_half = om__psi_half_f16c,
		.psi_convert = om__psi_convert_f16c,
	} },
	{ OM_KERNEL_AVX2, CPU_AVX2 | CPU_FMA, {
		.psi = om__psi_avx2,
		.place = om__raster_place_avx2,
		.land_row = om__raster_land_row_avx2,
		.first = om__raster_first_avx2,
		.open = om__raster_open_avx2,
		.strain = om__folds_strain_avx2,
		.solve = om__solve_avx2,
		.simd = true,
	} },
#endif
	{ OM_KERNEL_PORTABLE, 0, {
		.psi = om__psi_portable,
		.psi_half = om__psi_half_portable,
		.place = om__raster_place_portable,
		.first = om__raster_first_portable,
		.open = om__raster_open_portable,
		.strain = om__folds_strain_portable,
		.solve = om__solve_portable,
		.rest = om__points_rest_portable,
	} },
};

/* The order of width: OM_KERNEL_AUTO asks for the widest. */
static int
width(enum om_kernel kernel)
{
	return kernel == OM_KERNEL_AUTO ? OM_KERNEL_AVX512 : (int)kernel;
}

int
om__warp_ops_select(enum om_kernel kernel, struct om__warp_ops *out)
{
	unsigned cpu = cpu_flags();
	struct om__warp_ops ops = { 0 };
	int w = width(kernel);

	if (kernel != OM_KERNEL_AUTO && kernel != OM_KERNEL_PORTABLE &&
	    kernel != OM_KERNEL_AVX2 && kernel != OM_KERNEL_AVX512)
		return -EINVAL;
	/* an explicit kernel needs its own row's flags (the first of its
	 * width is the one with the fewest) */
	if (kernel != OM_KERNEL_AUTO) {
		unsigned need = ~0u;

		for (size_t i = 0; i < sizeof(table) / sizeof(table[0]); i++)
			if (width(table[i].kernel) == w)
				need &= table[i].cpu;
		if (need == ~0u || (cpu & need) != need)
			return -ENOTSUP;
	}
	for (size_t i = 0; i < sizeof(table) / sizeof(table[0]); i++) {
		const struct row *r = &table[i];

		if (width(r->kernel) > w || (cpu & r->cpu) != r->cpu)
			continue;
#define TAKE(f) ops.f = ops.f ? ops.f : r->ops.f
		TAKE(psi);
		TAKE(psi_half);
		TAKE(psi_convert);
		TAKE(place);
		TAKE(land_row);
		TAKE(first);
		TAKE(open);
		TAKE(strain);
		TAKE(solve);
		TAKE(rest);
#undef TAKE
		ops.simd = ops.simd || r->ops.simd;
	}
	*out = ops;
	return 0;
}
