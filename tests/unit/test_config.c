/*
 * The server's configuration file (server/conffile.c): keys become
 * --key=value arguments before the command line's, so flags override the
 * file; every refusal names the file and line.
 */
#include "config.h"

#include <errno.h>
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "conffile.h"
#include "test.h"

static const struct option opts[] = {
	{ "listen", required_argument, NULL, 1 },
	{ "port", required_argument, NULL, 2 },
	{ "store", required_argument, NULL, 3 },
	{ "verbose", no_argument, NULL, 4 },
	{ "no-demo", no_argument, NULL, 5 },
	{ "help", no_argument, NULL, 6 },
	{ NULL, 0, NULL, 0 },
};

static char dir[] = "/tmp/omote-test-config-XXXXXX";
static char path[256];
static char err[256];

static const char *
write_conf(const char *text)
{
	FILE *f = fopen(path, "w");

	CHECK(f != NULL);
	if (f) {
		fputs(text, f);
		fclose(f);
	}
	return path;
}

/* Expands argv (NULL-terminated literal list) into *out; returns rc. */
static int
expand(char **argv, int *argc_out, char ***out)
{
	int argc = 0;

	while (argv[argc])
		argc++;
	err[0] = '\0';
	return srv_conffile_expand(argc, argv, opts, argc_out, out, err,
				   sizeof(err));
}

static void
check_vec(char **got, int n, const char *const *want)
{
	int i;

	for (i = 0; want[i]; i++) {
		CHECK(i < n);
		if (i >= n)
			return;
		if (strcmp(got[i], want[i])) {
			printf("# argv[%d] = '%s', expected '%s'\n", i, got[i],
			       want[i]);
			CHECK(!"argument differs");
		}
	}
	CHECK_INT_EQ(n, i);
	CHECK(got[n] == NULL);
}

static void
without_config_is_a_copy(void)
{
	char *argv[] = { "omote-server", "--port", "9", NULL };
	const char *want[] = { "omote-server", "--port", "9", NULL };
	char **out;
	int n;

	CHECK_INT_EQ(expand(argv, &n, &out), 0);
	check_vec(out, n, want);
	CHECK(out[1] != argv[1]);	/* owned copies */
	srv_conffile_free(out);
}

static void
file_goes_before_flags(void)
{
	char *argv[] = { "omote-server", "--port", "9", "--config",
		(char *)write_conf("# a comment\n\n  listen = 0.0.0.0  \n"
				   "port=8080\r\n\t# indented comment\n"
				   "store = /var/lib/omote # not a comment\n"
				   "verbose = true\nno-demo = false\n"),
		"--verbose", NULL };
	const char *want[] = { "omote-server", "--listen=0.0.0.0",
		"--port=8080", "--store=/var/lib/omote # not a comment",
		"--verbose", "--port", "9", "--verbose", NULL };
	char **out;
	int n;

	CHECK_INT_EQ(expand(argv, &n, &out), 0);
	check_vec(out, n, want);
	srv_conffile_free(out);
}

/* getopt_long sees the command line's --port last: the flag wins. */
static void
flag_overrides_file(void)
{
	char *argv[] = { "omote-server", "--config=", "--port=9", NULL };
	char conf[300], **out;
	const char *port = NULL;
	int n, c;

	snprintf(conf, sizeof(conf), "--config=%s",
		 write_conf("port = 8080\nlisten = ::1\n"));
	argv[1] = conf;
	CHECK_INT_EQ(expand(argv, &n, &out), 0);
	CHECK_INT_EQ(n, 4);
	optind = 1;
	while ((c = getopt_long(n, out, "", opts, NULL)) != -1)
		if (c == 2)
			port = optarg;
	CHECK(port && !strcmp(port, "9"));
	CHECK_INT_EQ(optind, n);
	srv_conffile_free(out);
}

static void
refused(const char *text, const char *message)
{
	char *argv[] = { "omote-server", "--config", (char *)write_conf(text),
		NULL };
	char **out = NULL;
	int n = -1;

	CHECK_INT_EQ(expand(argv, &n, &out), -EINVAL);
	CHECK_STR_CONTAINS(err, path);
	CHECK_STR_CONTAINS(err, message);
	CHECK(out == NULL && n == -1);
}

static void
bad_lines_name_file_and_line(void)
{
	refused("port = 1\nbogus = 3\n", ":2: unknown key 'bogus'");
	refused("# c\n\nport 8080\n", ":3: expected 'key = value', got "
		"'port 8080'");
	refused("= 3\n", ":1: a key is missing before '='");
	refused("listen =\n", ":1: 'listen' needs a value");
	refused("verbose = yes\n", ":1: 'verbose' takes true or false, not "
		"'yes'");
	refused("config = /etc/other.conf\n", ":1: unknown key 'config'");
	refused("help = true\n", ":1: unknown key 'help'");
	refused("--port = 1\n", ":1: unknown key '--port'");
}

static void
nul_byte_is_refused(void)
{
	FILE *f = fopen(path, "w");
	char *argv[] = { "omote-server", "--config", path, NULL };
	char **out;
	int n;

	CHECK(f != NULL);
	if (!f)
		return;
	fwrite("port = 1\nx\0y = 2\n", 1, 17, f);
	fclose(f);
	CHECK_INT_EQ(expand(argv, &n, &out), -EINVAL);
	CHECK_STR_CONTAINS(err, ":2: a NUL byte");
}

static void
bad_config_flag(void)
{
	char missing[300];
	char *a1[] = { "omote-server", "--config", NULL };
	char *a2[] = { "omote-server", "--config=", NULL };
	char *a3[] = { "omote-server", "--config", path, "--config", path,
		NULL };
	char *a4[] = { "omote-server", "--config", missing, NULL };
	char *a5[] = { "omote-server", "--", "--config", "x", NULL };
	const char *w5[] = { "omote-server", "--", "--config", "x", NULL };
	char **out;
	int n;

	write_conf("port = 1\n");
	snprintf(missing, sizeof(missing), "%s/missing.conf", dir);
	CHECK_INT_EQ(expand(a1, &n, &out), -EINVAL);
	CHECK_STR_CONTAINS(err, "--config needs a file");
	CHECK_INT_EQ(expand(a2, &n, &out), -EINVAL);
	CHECK_STR_CONTAINS(err, "--config needs a file");
	CHECK_INT_EQ(expand(a3, &n, &out), -EINVAL);
	CHECK_STR_CONTAINS(err, "--config given twice");
	CHECK_INT_EQ(expand(a4, &n, &out), -ENOENT);
	CHECK_STR_CONTAINS(err, missing);
	CHECK_STR_CONTAINS(err, "No such file");
	CHECK_INT_EQ(expand(a5, &n, &out), 0);	/* after "--": an operand */
	check_vec(out, n, w5);
	srv_conffile_free(out);
	srv_conffile_free(NULL);
}

int
main(void)
{
	CHECK(mkdtemp(dir) != NULL);
	snprintf(path, sizeof(path), "%s/omote.conf", dir);
	RUN(without_config_is_a_copy);
	RUN(file_goes_before_flags);
	RUN(flag_overrides_file);
	RUN(bad_lines_name_file_and_line);
	RUN(nul_byte_is_refused);
	RUN(bad_config_flag);
	unlink(path);
	rmdir(dir);
	return test_done();
}
