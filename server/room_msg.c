/*
 * The messages of an avatar's outputs (see room.h): each encoded once, on
 * the first viewer that needs it, and cached on the output (a delta per
 * base frame), so every viewer with the same frame gets the same bytes.
 * Service thread only.
 */
#include "config.h"

#include "codec.h"
#include "omote.pb-c.h"
#include "room.h"

struct srv_msg *
srv_avatar_message(struct srv_avatar *a, struct srv_output *o,
		   const struct srv_view *v)
{
	int mode = v->mode;
	uint64_t have = v->have;
	bool key = v->want_key || !v->have;
	struct srv_output *base = NULL;
	int slot = -1;

	if (mode == OMOTE__V1__MODE__BASIS) {
		if (!o->basis)
			o->basis = srv_codec_basis_weights(o);
		return o->basis;
	}
	if (mode == OMOTE__V1__MODE__COEFFS) {	/* one message for all */
		if (!o->coeffs)
			o->coeffs = srv_codec_coeffs(o);
		return o->coeffs;
	}
	if (mode == SRV_MODE_PACKED)	/* srv_avatar_latest checked it */
		return !key && have && have == o->packed_base &&
			o->packed_delta ? o->packed_delta : o->packed_key;
	if (!key && have)
		for (int i = 0; i < SRV_OUTPUT_RING; i++)
			if (a->out[i] && a->out[i]->frame_no == have &&
			    srv_output_has_mode(a->out[i], mode))
				base = a->out[i];
	if (!base) {
		struct srv_msg **k = mode == OMOTE__V1__MODE__FRAME ?
			&o->frame_key : &o->mesh_key;

		if (!*k)
			*k = mode == OMOTE__V1__MODE__FRAME ?
				srv_codec_frame(o, NULL) :
				srv_codec_mesh_delta(o, NULL);
		return *k;
	}
	for (int i = 0; i < SRV_DELTA_CACHE; i++) {
		if (o->delta[i].base == base->frame_no) {
			slot = i;
			break;
		}
		if (slot < 0 && !o->delta[i].base)
			slot = i;
	}
	if (slot < 0)
		slot = 0;	/* more bases than slots: the ring prevents it */
	if (o->delta[slot].base != base->frame_no) {
		srv_msg_unref(o->delta[slot].frame);
		srv_msg_unref(o->delta[slot].mesh);
		o->delta[slot].frame = o->delta[slot].mesh = NULL;
		o->delta[slot].base = base->frame_no;
	}
	if (mode == OMOTE__V1__MODE__FRAME) {
		if (!o->delta[slot].frame)
			o->delta[slot].frame = srv_codec_frame(o, base);
		return o->delta[slot].frame;
	}
	if (!o->delta[slot].mesh)
		o->delta[slot].mesh = srv_codec_mesh_delta(o, base);
	return o->delta[slot].mesh;
}

struct srv_msg *
srv_avatar_coeffs_init(struct srv_avatar *a)
{
	if (!a->coeffs_init)
		a->coeffs_init = srv_codec_coeffs_init(a->engine);
	return a->coeffs_init;
}
