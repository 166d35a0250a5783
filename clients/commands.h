/* The subcommands of `omote`, one file each (clients/cmd_*.c). */
#ifndef OM_COMMANDS_H
#define OM_COMMANDS_H

/* X(NAME, SUMMARY) for each, in the order `omote --help` lists them; each
 * cmd_NAME returns the process exit status: 0 ok, 1 failure, 2 usage. */
#define OMOTE_COMMANDS(X) \
	X(analyze, "measure the six expressions: dataset -> model") \
	X(synth, "warp a neutral scan into an expression blend") \
	X(render, "draw a shaded 3-D view of a scan as PNG") \
	X(import, "turn a mesh (glb, obj, ply, vtk) into a cylindrical scan") \
	X(landmarks, "propose a scan's 11 enrolment points") \
	X(export, "write glTF 2.0 with six personal morph targets") \
	X(enroll, "enrol an avatar on a server") \
	X(stream, "publish emotion weights to a server") \
	X(view, "receive and save an avatar's frames") \
	X(record, "record a timed emotion stream (JSON lines)") \
	X(replay, "replay a recorded emotion stream") \
	X(load, "load-test a server on loopback")

#define OMOTE_DECLARE(name, summary) int cmd_##name(int argc, char **argv);
OMOTE_COMMANDS(OMOTE_DECLARE)
#undef OMOTE_DECLARE

#endif
