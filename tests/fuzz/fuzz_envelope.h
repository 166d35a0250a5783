/*
 * The input format of fuzz_envelope, shared with make_envelope_seeds:
 *   byte 0: the scenario (FZ_* below): which path session A opens, what it
 *           says first, which other sessions exist;
 *   then records: flags (1 byte, FZ_REC_*), length (2 bytes, little-endian),
 *           that many bytes: one WebSocket message. A short last record
 *           takes what is left.
 */
#ifndef OM_FUZZ_ENVELOPE_H
#define OM_FUZZ_ENVELOPE_H

/* The avatar every input finds enrolled, and its tokens. */
#define FZ_AVATAR "fz"
#define FZ_PUBLISH_TOKEN "0123456789abcdef0123456789abcdef"
#define FZ_VIEW_TOKEN "fedcba9876543210fedcba9876543210"
#define FZ_ADMIN_TOKEN "fuzz-admin-token-0123456789abcdef"
#define FZ_SCAN_COLS 40
#define FZ_SCAN_ROWS 36

/* byte 0 */
#define FZ_PATH_MASK 0x03	/* A's path: */
#define FZ_PATH_AVATAR 0	/*   /v1/avatars/fz */
#define FZ_PATH_ADMIN 1		/*   /v1/admin */
#define FZ_PATH_UNKNOWN 2	/*   /v1/avatars/nobody */
#define FZ_PATH_BAD 3		/*   /v1/other */
#define FZ_HELLO_SHIFT 2	/* A first says (2 bits): */
#define FZ_HELLO_NONE 0		/*   nothing (state HELLO) */
#define FZ_HELLO_PUBLISHER 1	/*   a valid publisher Hello */
#define FZ_HELLO_VIEWER 2	/*   a valid viewer Hello, mode below */
#define FZ_HELLO_BOTH 3		/*   viewer Hello; session C publishes */
#define FZ_MODE_SHIFT 4		/* the viewer's mode (2 bits) */
#define FZ_OBSERVER 0x40	/* session B: a FRAME viewer that reads */
#define FZ_DEAD_PEER 0x80	/* A's writes fail after its Hello */

/* record flags */
#define FZ_REC_TARGET_MASK 0x03	/* 0: A, 1: B, 2: C, 3: A */
#define FZ_REC_FRAGMENTS 0x04	/* delivered in two fragments */
#define FZ_REC_TEXT 0x08	/* a text frame */
#define FZ_REC_TIME_SHIFT 4	/* then the clock advances 20 ms x (3 bits) */
#define FZ_REC_NO_READ 0x80	/* nobody reads replies after this one */

#endif
