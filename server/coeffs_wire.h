/*
 * The Envelope{Coeffs} of one frame written by hand: the same bytes
 * protobuf-c packs (proto3: zero scalars left out, the weights packed),
 * without its descriptor walk, size pass and allocation, straight into a
 * buffer the caller reuses. tests/unit/test_coeffs_wire.c checks it against
 * protobuf-c.
 */
#ifndef SRV_COEFFS_WIRE_H
#define SRV_COEFFS_WIRE_H

#include <stddef.h>
#include <stdint.h>

#include "core/model.h"

struct srv_coeffs_frame {
	uint64_t seq, client_time_us, frame_no;
	const float *weights;		/* OM_EXPR_COUNT */
	const float *alpha;		/* n_alpha, points x 3 */
	size_t n_alpha;
};

/* Bytes srv_coeffs_wire() writes at most for n_alpha floats of alpha. */
size_t srv_coeffs_wire_max(size_t n_alpha);

/* Writes f's Envelope at p (srv_coeffs_wire_max(f->n_alpha) bytes) and
 * returns its length. */
size_t srv_coeffs_wire(const struct srv_coeffs_frame *f, uint8_t *p);

#endif
