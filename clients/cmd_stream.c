/* omote stream: placeholder until its issue lands; replaced, not extended. */
#include "config.h"

#include "cli.h"
#include "commands.h"

int
cmd_stream(int argc, char **argv)
{
	cli_error("not built yet");
	return 1;
}
