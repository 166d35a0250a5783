/*
 * Instances sharing one store (see share.h). Only the meta file (about 200
 * bytes) is read on every Hello; the whole profile is read, on the service
 * thread and with plain syscalls, only when it is new to this instance:
 * once per avatar and instance, a few milliseconds for a 512 x 450 scan.
 */
#include "config.h"

#include <errno.h>
#include <string.h>

#include "admin.h"
#include "log.h"
#include "omote.pb-c.h"
#include "room.h"
#include "share.h"
#include "store.h"

struct srv_avatar *
srv_share_sync(struct srv *s, const char *id, struct srv_avatar *known)
{
	struct srv_profile p;
	struct srv_avatar *a;
	int rc;

	if (known && known->demo)
		return known;
	rc = srv_store_peek(s->store, id, &p);
	if (rc == -ENOENT && known) {
		srv_info("avatar %s: deleted through another instance", id);
		srv_avatar_evict(known, OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR,
				 "the avatar was deleted");
		srv_avatar_unlist(known);
		return NULL;
	}
	if (rc < 0 || (known && !strcmp(p.publish_hash, known->publish_hash) &&
		       !strcmp(p.view_hash, known->view_hash)))
		return known;
	rc = srv_store_load_one(s->store, NULL, id, &p);
	if (rc < 0) {
		if (rc != -ENOENT)
			srv_warn("avatar %s: in the store but unreadable: %s",
				 id, strerror(-rc));
		return known;
	}
	if (known) {
		srv_avatar_evict(known, OMOTE__V1__ERROR_CODE__UNKNOWN_AVATAR,
				 "the avatar was re-enrolled; reconnect with "
				 "its new token");
		srv_avatar_unlist(known);
	}
	srv_info("avatar %s: %s through another instance; loading it from the "
		 "store", id, known ? "re-enrolled" : "enrolled");
	a = srv_avatar_new(s, id);
	srv_avatar_load(a, &p);
	return a;
}
