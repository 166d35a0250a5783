/*
 * The server's view of core: an avatar's precomputed warp (from the stored
 * profile bytes), its grid mesh, and the quantised outputs of one frame.
 * An engine is read-only after creation and shared by all jobs; a
 * srv_synth is one job's scratch (one thread at a time).
 */
#ifndef SRV_ENGINE_H
#define SRV_ENGINE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "core/model.h"
#include "store.h"

struct om_crease;

/* Quantisation steps of the wire (Welcome.range_unit_mm, mesh_unit_mm). */
#define SRV_RANGE_UNIT_MM 0.05f
#define SRV_MESH_UNIT_MM 0.01f

struct srv_engine;
struct srv_synth;

/*
 * Decodes and precomputes a profile: EXR (BAD_SCAN), landmarks
 * (BAD_LANDMARKS), model (BAD_LANDMARKS for a bad model file: it is part of
 * the enrolment's point data), domain, head frame and RBF solve
 * (ENROLL_FAILED); with `basis`, also the six per-expression fields.
 * `model` is used when the profile has none. On failure returns -errno and
 * stores an omote.v1.ErrorCode in *code and a message in msg.
 */
typedef void (*srv_progress_fn)(void *user, const char *stage,
				float fraction);

/* `progress` (may be NULL) hears of each stage as it starts. The mesh of
 * MESH and BASIS is a view mesh of at most view_vertices vertices
 * (om_basis_view_mesh_create; 0: the finest), synthesised by a subset warp
 * at its vertices. The full-grid warp that FRAME needs is not built here
 * (srv_engine_full_build). */
int srv_engine_create(const struct srv_profile *p,
		      const struct om_model *model, size_t view_vertices,
		      srv_progress_fn progress, void *user,
		      struct srv_engine **out, int *code, char *msg,
		      size_t msg_len);
void srv_engine_destroy(struct srv_engine *e);

struct srv_geometry {
	int cols, rows;
	float pitch_mm, top_y_mm;
	size_t vertex_count;		/* mesh vertices */
	size_t triangle_count;
	size_t region_vertices;		/* vertices that can move */
	size_t psi_bytes;
	bool basis_exact;		/* cartesian domain: blends are exact */
	const char *domain;
};

/*
 * Builds the full-grid warp of the engine's avatar for FRAME, with
 * half-precision Psi when the CPU has F16C (else float). Any thread (reads
 * only); the warp is the caller's until srv_engine_full_set takes it.
 * Returns 0 or -errno with a message.
 */
struct om_warp;
int srv_engine_full_build(const struct srv_engine *e, struct om_warp **out,
			  char *msg, size_t msg_len);

/*
 * Installs `full` (taken over; NULL drops the current one). Only while no
 * job uses the engine: every srv_synth notices and remakes its full synth.
 */
void srv_engine_full_set(struct srv_engine *e, struct om_warp *full);
bool srv_engine_has_full(const struct srv_engine *e);

/* Heap bytes of the engine (an estimate from its tables' sizes), with or
 * without the full warp. */
size_t srv_engine_bytes(const struct srv_engine *e, bool with_full);

void srv_engine_geometry(const struct srv_engine *e, struct srv_geometry *g);

/* The neutral mesh (borrowed, valid while the engine lives). */
struct om_eye;

struct srv_mesh_view {
	size_t vertex_count, triangle_count;
	const float *position;		/* V x 3, mm */
	const float *uv;		/* V x 2 */
	const uint32_t *index;		/* T x 3 */
	int tex_w, tex_h;
	const uint8_t *texture;		/* tex_w x tex_h x 3 sRGB */
	const float *basis;		/* 6 x V x 3 mm, weight 1 each */
	/* COEFFS: the view mesh's Psi, V x points float (zero rows for the
	 * vertices that cannot move), the grid pixel of each vertex and the
	 * image domain's scales */
	const float *psi;
	size_t points;
	const uint32_t *pixel;		/* V: r * cols + c */
	double s_c, s_r;
	/* MESH, COEFFS: the closed eyes (core/eyeball.h) and, for COEFFS,
	 * their lift rows (n_eyes x OM_EYE_LIFTS x points floats) */
	const struct om_eye *eyes;
	int n_eyes;
	const float *eye_rows;
	/* every mode: the neutral slit's row and the upper lip's linear
	 * colour (three -1: none) at columns slit_c0 .. slit_c0 + slit_n - 1
	 * (slit_n 0: no slit; core/warp.h's om_warp_slit_row, _lip_rgb) */
	int slit_c0, slit_n;
	const float *slit_row, *slit_rgb;
	/* every mode: the crease under a lowered brow (core/crease.h;
	 * n_eyes 0: none) */
	const struct om_crease *crease;
	/* every mode with a slit: the chin tip's neutral texture pixel (NULL:
	 * none) and its drop (mm) at weight 1 of each expression
	 * (MeshInit.chin) */
	const float *chin_px, *chin_drop;
};

void srv_engine_mesh(const struct srv_engine *e, struct srv_mesh_view *m);

/* The server's --no-folds: MeshInit carries no crease, so that the mesh
 * modes' pages draw none either, as FRAME does not. Before the MeshInits
 * are made, on the worker that made the engine. */
void srv_engine_drop_crease(struct srv_engine *e);

/*
 * The wire's quantisation of n pixels: range rho (mm) to SRV_RANGE_UNIT_MM
 * steps (0: no data), linear colour (3 n) to sRGB 8-bit. With `simd`, AVX2
 * when the CPU has it; both give the same bytes (test_quantise).
 */
void srv_engine_quantise(const float *rho, const float *lin, size_t n,
			 uint16_t *range, uint8_t *rgb, bool simd);

int srv_synth_create(const struct srv_engine *e, struct srv_synth **out);
void srv_synth_destroy(struct srv_synth *s);

/* Whether FRAME's colour is shaded by folds (core/folds.h); default off. */
void srv_synth_set_folds(struct srv_synth *s, bool on);

/*
 * Synthesises weights w. With range/rgb (cols x rows, x 3), writes the
 * quantised warped frame (-EAGAIN when the engine has no full warp); with
 * mesh (V x 3), the quantised displacement of every view mesh vertex in
 * SRV_MESH_UNIT_MM. Returns 0 or -errno (logged).
 */
int srv_synth_run(struct srv_synth *s, const double w[OM_EXPR_COUNT],
		  uint16_t *range, uint8_t *rgb, int16_t *mesh);

/* MESH: the lifts of the closed eyes (SRV_EYE_LIFTS_MAX floats, the
 * eyes of srv_mesh_view in order, core/eyeball.h) after a run with mesh;
 * returns how many were written, 0 when no eye's lid rose. */
#define SRV_EYE_LIFTS_MAX 12
int srv_synth_eye_lifts(const struct srv_synth *s, float *lifts);

/* The model's point count n: a COEFFS frame's alpha is n x 3 floats. */
int srv_engine_points(const struct srv_engine *e);

/*
 * COEFFS: the RBF coefficients of weights w (n x 3 float, n the model's
 * points, point-major: alpha[i * 3 + k]). With `solve`, only targets and
 * one dgetrs (no Psi alpha); without, those of the last srv_synth_run of
 * the view mesh, which must have had the same w. Returns 0 or -errno.
 */
int srv_synth_alpha(struct srv_synth *s, const double w[OM_EXPR_COUNT],
		    bool solve, float *alpha);

/* Parses a domain name; -EINVAL otherwise. */
int srv_domain_check(const char *name);

#endif
