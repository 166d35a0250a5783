/*
 * `omote`: the command line. Dispatches to one subcommand per file; every
 * subcommand has --help.
 */
#include "config.h"

#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "commands.h"

static const struct {
	const char *name;
	int (*fn)(int argc, char **argv);
	const char *summary;
} commands[] = {
#define OMOTE_ENTRY(name, summary) { #name, cmd_##name, summary },
	OMOTE_COMMANDS(OMOTE_ENTRY)
#undef OMOTE_ENTRY
};

static void
usage(FILE *out)
{
	fprintf(out, "usage: omote COMMAND [OPTIONS]\n\ncommands:\n");
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		fprintf(out, "  %-9s %s\n", commands[i].name,
			commands[i].summary);
	fprintf(out, "\n'omote COMMAND --help' describes one command.\n"
		     "omote %s\n", OMOTE_VERSION);
}

int
main(int argc, char **argv)
{
	if (argc < 2) {
		usage(stderr);
		return 2;
	}
	if (!strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") ||
	    !strcmp(argv[1], "help")) {
		usage(stdout);
		return 0;
	}
	if (!strcmp(argv[1], "--version")) {
		printf("omote %s\n", OMOTE_VERSION);
		return 0;
	}
	for (size_t i = 0; i < sizeof(commands) / sizeof(commands[0]); i++)
		if (!strcmp(argv[1], commands[i].name)) {
			cli_set_command(commands[i].name);
			return commands[i].fn(argc - 1, argv + 1);
		}
	fprintf(stderr, "omote: unknown command '%s'\n\n", argv[1]);
	usage(stderr);
	return 2;
}
