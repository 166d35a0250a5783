/*
 * JSON-lines emotion states (clients/jsonl.h), parsed with jansson. Every
 * field is validated here so that all commands that read such lines refuse
 * the same things with the same words.
 */
#include "config.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

#include "core/log.h"
#include "jsonl.h"

/* A bad line: its reason into why, -EINVAL. */
#define fail(why, why_len, ...) om_why(-EINVAL, why, why_len, __VA_ARGS__)

static bool
blank(const char *s, size_t len)
{
	for (size_t i = 0; i < len; i++)
		if (s[i] != ' ' && s[i] != '\t' && s[i] != '\r' &&
		    s[i] != '\n')
			return false;
	return true;
}

int
jsonl_parse(const char *line, size_t len, struct jsonl_emotion *out,
	    char *why, size_t why_len)
{
	struct jsonl_emotion e;
	json_error_t jerr;
	json_t *root, *value;
	const char *key;
	int ret = 0;

	if (blank(line, len))
		return 1;
	memset(&e, 0, sizeof(e));
	/* JSON_DISABLE_EOF_CHECK is not used: trailing garbage is an error */
	root = json_loadb(line, len, JSON_REJECT_DUPLICATES, &jerr);
	if (!root)
		return fail(why, why_len, "not JSON: %s (column %d)",
			    jerr.text, jerr.column);
	if (!json_is_object(root)) {
		ret = fail(why, why_len, "not a JSON object");
		goto out;
	}
	json_object_foreach(root, key, value) {
		int k = om_expr_find(key);
		double v;

		if (!strcmp(key, "transition_ms")) {
			json_int_t ms;

			if (json_is_real(value) &&
			    json_real_value(value) ==
				    floor(json_real_value(value)) &&
			    fabs(json_real_value(value)) < 1e9) {
				ms = (json_int_t)json_real_value(value);
			} else if (json_is_integer(value)) {
				ms = json_integer_value(value);
			} else {
				ret = fail(why, why_len, "transition_ms: not a "
					   "whole number of milliseconds");
				goto out;
			}
			if (ms < 0 || ms > JSONL_TRANSITION_MAX_MS) {
				ret = fail(why, why_len, "transition_ms: %lld "
					   "is outside [0, %d]", (long long)ms,
					   JSONL_TRANSITION_MAX_MS);
				goto out;
			}
			e.transition_ms = (unsigned)ms;
			e.has_transition = true;
			continue;
		}
		if (k < 0 && strcmp(key, "t")) {
			ret = fail(why, why_len, "unknown key \"%s\" (expected "
				   "anger, disgust, fear, happiness, sadness, "
				   "surprise, transition_ms, t)", key);
			goto out;
		}
		if (!json_is_number(value)) {
			ret = fail(why, why_len, "%s: not a number", key);
			goto out;
		}
		v = json_number_value(value);
		if (!isfinite(v)) {
			ret = fail(why, why_len, "%s: not finite", key);
			goto out;
		}
		if (k < 0) {
			if (v < 0 || v > JSONL_T_MAX_S) {
				ret = fail(why, why_len, "t: %g s is outside "
					   "[0, %g]", v, JSONL_T_MAX_S);
				goto out;
			}
			e.has_t = true;
			e.t = v;
			continue;
		}
		if (v < OM_WEIGHT_MIN || v > OM_WEIGHT_MAX) {
			ret = fail(why, why_len, "%s: %g is outside [%g, %g]",
				   key, v, OM_WEIGHT_MIN, OM_WEIGHT_MAX);
			goto out;
		}
		e.weights[k] = v;
	}
	*out = e;
out:
	json_decref(root);
	return ret;
}

int
jsonl_format(const struct jsonl_emotion *e, char *buf, size_t cap)
{
	size_t n = 0;
	int r;

#define PUT(...)							\
	do {								\
		r = snprintf(buf + n, n < cap ? cap - n : 0, __VA_ARGS__); \
		if (r < 0 || (size_t)r >= (n < cap ? cap - n : 0))	\
			return -ENOSPC;					\
		n += (size_t)r;						\
	} while (0)

	PUT("{");
	for (int k = 0; k < OM_EXPR_COUNT; k++)
		if (e->weights[k] != 0)
			PUT("%s\"%s\":%.9g", n > 1 ? "," : "", om_expr_name(k),
			    e->weights[k]);
	if (e->transition_ms || e->has_transition)
		PUT("%s\"transition_ms\":%u", n > 1 ? "," : "",
		    e->transition_ms);
	if (e->has_t)
		PUT("%s\"t\":%.6f", n > 1 ? "," : "", e->t);
	PUT("}\n");
#undef PUT
	return (int)n;
}

int
jsonl_read(FILE *f,
	   int (*good)(void *user, struct jsonl_emotion *e, unsigned line),
	   void *user,
	   int (*bad)(void *bad_user, unsigned line, const char *why),
	   void *bad_user)
{
	char *line = NULL, why[256];
	size_t cap = 0;
	ssize_t len;
	unsigned no = 0;
	int ret = 0;

	while ((len = getline(&line, &cap, f)) >= 0) {
		struct jsonl_emotion e;
		int r;

		no++;
		r = jsonl_parse(line, (size_t)len, &e, why, sizeof(why));
		if (r == 1)
			continue;
		ret = r < 0 ? bad(bad_user, no, why) : good(user, &e, no);
		if (ret)
			break;
	}
	if (!ret && ferror(f))
		ret = -EIO;
	free(line);
	return ret;
}
