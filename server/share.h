/*
 * Several omote-server instances may share one store, with HAProxy routing
 * each avatar to one of them (deploy/haproxy.cfg). The store is then the
 * truth: a Hello checks it for avatars enrolled, re-enrolled or deleted
 * through another instance; --load-on-demand skips the preload and
 * --unload-idle drops avatars nobody watches. Service thread only.
 */
#ifndef SRV_SHARE_H
#define SRV_SHARE_H

#include "server.h"

/*
 * The avatar a Hello for `id` should use, given `known` (this instance's,
 * or NULL). Reads the profile's meta from the store: if the avatar is gone,
 * `known` is evicted and NULL returned; if another instance (re-)enrolled
 * it, the old one is evicted and a new avatar, LOADING from the store, is
 * returned. The demo avatar and store errors leave `known` as it is.
 */
struct srv_avatar *srv_share_sync(struct srv *s, const char *id,
				  struct srv_avatar *known);

/*
 * With --unload-idle S > 0, starts the sweep that unloads avatars that have
 * had no session and no job for S seconds (the store keeps them; the next
 * Hello loads them again): instances behind HAProxy then hold only the
 * avatars routed to them, not every avatar enrolled through them.
 */
void srv_share_start(struct srv *s);

#endif
