"""The deployment files checked with the real tools: YAML of deploy/k8s
parsed (python3-yaml) and cross-checked (probes, volumes, Secret, replicas
against HAProxy's server lines), both haproxy.cfg through `haproxy -c` and
kept in step, every omote.conf and flag list through the real omote-server
(the config is expanded and every value checked before --help exits), and
the systemd unit through `systemd-analyze verify`."""
import glob
import json
import os
import re
import shutil
import subprocess
import tempfile

import yaml

from omote_test import Server, ok, run

ROOT = os.environ.get("OMOTE_SOURCE_ROOT", ".")
DEPLOY = os.path.join(ROOT, "deploy")
SERVER = os.environ.get("OMOTE_SERVER", "omote-server")
HAPROXY = os.environ.get("OMOTE_HAPROXY", "/usr/sbin/haproxy")
tmp = tempfile.mkdtemp(prefix="omote-manifests-")


def docs(name):
    with open(os.path.join(DEPLOY, "k8s", name)) as f:
        return [d for d in yaml.safe_load_all(f) if d]


def one(name, kind):
    return next(d for d in docs(name) if d["kind"] == kind)


def server_accepts(args):
    """omote-server parses `args` (and any --config file) without error."""
    r = subprocess.run([SERVER, *args, "--help"], capture_output=True,
                       text=True, timeout=10)
    return r.returncode == 0, r.stderr.strip()


def haproxy_check(cfg_text):
    path = os.path.join(tmp, "check.cfg")
    with open(path, "w") as f:
        f.write(cfg_text)
    r = subprocess.run([HAPROXY, "-c", "-f", path], capture_output=True,
                       text=True, timeout=10)
    return r.returncode == 0, r.stdout + r.stderr


def directives(cfg_text, section):
    """Lines of one section, without comments, server lines or binds:
    what both configurations must share."""
    out, cur = [], None
    for line in cfg_text.splitlines():
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        if not line[0].isspace():
            cur = s
            continue
        if cur == section and not s.startswith(("server ", "bind ")):
            out.append(re.sub(r"\s+", " ", s))
    return out


def k8s_cfg():
    return one("haproxy.yaml", "ConfigMap")["data"]["haproxy.cfg"]


async def test_yaml():
    kinds = {}
    for path in sorted(glob.glob(os.path.join(DEPLOY, "k8s", "*.yaml"))):
        with open(path) as f:
            kinds[os.path.basename(path)] = [
                d["kind"] for d in yaml.safe_load_all(f) if d]
    ok(kinds == {
        "haproxy.yaml": ["ConfigMap", "Deployment", "Service"],
        "kustomization.yaml": ["Kustomization"],
        "omote-server.yaml": ["ConfigMap", "Service", "StatefulSet",
                              "PodDisruptionBudget"],
        "secret.example.yaml": ["Secret"],
        "store-pvc.yaml": ["PersistentVolumeClaim"]},
        "deploy/k8s/*.yaml parse, with the expected objects", str(kinds))
    k = one("kustomization.yaml", "Kustomization")
    ok("secret.example.yaml" not in k["resources"] and all(
        os.path.exists(os.path.join(DEPLOY, "k8s", r))
        for r in k["resources"]),
       "kustomization lists existing files and never the example Secret",
       str(k["resources"]))


async def test_statefulset():
    sts = one("omote-server.yaml", "StatefulSet")
    pod = sts["spec"]["template"]["spec"]
    c = pod["containers"][0]
    ports = {p["name"]: p["containerPort"] for p in c["ports"]}
    probes = [c["readinessProbe"]["httpGet"], c["livenessProbe"]["httpGet"]]
    ok(all(p["path"] == "/healthz" and ports.get(p["port"]) == 8080
           for p in probes), "readiness and liveness probe /healthz on 8080",
       str(probes))
    mounts = {m["name"]: m["mountPath"] for m in c["volumeMounts"]}
    vols = {v["name"]: v for v in pod["volumes"]}
    pvc = one("store-pvc.yaml", "PersistentVolumeClaim")
    ok(mounts.get("store") == "/var/lib/omote" and
       vols["store"]["persistentVolumeClaim"]["claimName"] ==
       pvc["metadata"]["name"] and
       pvc["spec"]["accessModes"] == ["ReadWriteMany"],
       "every pod mounts the one ReadWriteMany store at /var/lib/omote",
       f"{mounts} {pvc['spec']}")
    args = c["args"]
    token = args[args.index("--admin-token-file") + 1]
    secret = one("secret.example.yaml", "Secret")
    ok(os.path.dirname(token) == mounts.get("admin") and
       vols["admin"]["secret"]["secretName"] == secret["metadata"]["name"]
       and os.path.basename(token) in secret["stringData"],
       "the admin token is a file from the Secret, not an argument", token)
    conf = args[args.index("--config") + 1]
    cm = one("omote-server.yaml", "ConfigMap")
    ok(os.path.dirname(conf) == mounts.get("config") and
       vols["config"]["configMap"]["name"] == cm["metadata"]["name"] and
       os.path.basename(conf) in cm["data"],
       "--config names the mounted ConfigMap", conf)
    path = os.path.join(tmp, "omote.conf")
    with open(path, "w") as f:
        f.write(cm["data"]["omote.conf"])
    # The pod's arguments: the image's entrypoint flags, then args.
    with open(os.path.join(DEPLOY, "Containerfile")) as f:
        cf = f.read()
    m = re.search(r'^ENTRYPOINT (\[.*?\])$', cf.replace("\\\n", ""),
                  re.M | re.S)
    entry = json.loads(m.group(1))[1:] if m else []
    a = [path if x == conf else x for x in args if x != token]
    good, err = server_accepts(entry + [x for x in a
                                        if x != "--admin-token-file"])
    ok(m is not None and good, "omote-server accepts the Containerfile's "
       "entrypoint flags and the ConfigMap's omote.conf", err)
    r = c["resources"]
    ok(r["requests"]["cpu"] and r["requests"]["memory"] and
       r["limits"]["memory"], "resource requests and a memory limit are set",
       str(r))
    good, err = server_accepts(["--config",
                                os.path.join(DEPLOY, "omote.conf")])
    ok(good, "omote-server accepts deploy/omote.conf", err)
    wrong = conf_defaults_differ(os.path.join(DEPLOY, "omote.conf"))
    ok(not wrong, "deploy/omote.conf's 'defaults shown' are --help's "
       "defaults", "; ".join(wrong))


def conf_defaults_differ(path):
    """The lines of path's '# Limits (defaults shown' block whose value is
    not the default that omote-server --help gives for that flag."""
    helptext = subprocess.run([SERVER, "--help"], capture_output=True,
                              text=True, timeout=10).stdout
    wrong, block = [], False
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if line.startswith("# Limits (defaults shown"):
                block = True
                continue
            if block and not line:
                break
            if not block or line.startswith("#"):
                continue
            key, value = (x.strip() for x in line.split("=", 1))
            # "--key ARG   what (default V" or "... (V)" on the flag's line
            m = re.search(r"^\s*--%s\b[^\n]*?\((?:default )?([^;)]+)"
                          % re.escape(key), helptext, re.M)
            if not m:
                wrong.append(f"{path}:{n}: {key}: no default in --help")
            elif m.group(1).strip() != value:
                wrong.append(f"{path}:{n}: {key} = {value}, --help's "
                             f"default is {m.group(1).strip()}")
    if not block:
        wrong.append(f"{path}: no '# Limits (defaults shown' block")
    return wrong


async def test_haproxy_configs():
    with open(os.path.join(DEPLOY, "haproxy.cfg")) as f:
        local = f.read()
    good, out = haproxy_check(local)
    ok(good, "haproxy -c accepts deploy/haproxy.cfg", out)
    good, out = haproxy_check(k8s_cfg())
    ok(good, "haproxy -c accepts the ConfigMap's haproxy.cfg", out)
    same = all(directives(local, s) == directives(k8s_cfg(), s)
               for s in ("defaults", "frontend omote"))
    lb = directives(local, "backend omote")
    kb = directives(k8s_cfg(), "backend omote")
    ok(same and lb[:-1] == kb[:-1] and "balance uri path-only" in lb and
       "hash-type consistent" in lb and kb[-1].startswith(lb[-1]),
       "both configurations route and time out alike", f"{lb}\n{kb}")
    sts = one("omote-server.yaml", "StatefulSet")
    ns = one("kustomization.yaml", "Kustomization")["namespace"]
    want = [f"server {sts['metadata']['name']}-{i} "
            f"{sts['metadata']['name']}-{i}.{sts['spec']['serviceName']}."
            f"{ns}.svc.cluster.local:8080 id {i + 1}"
            for i in range(sts["spec"]["replicas"])]
    got = [re.sub(r"\s+", " ", x.strip()) for x in k8s_cfg().splitlines()
           if x.strip().startswith("server ")]
    ok(got == want, "HAProxy names every StatefulSet pod, with fixed ids",
       "\n".join(got))


async def test_systemd_unit():
    sa = shutil.which("systemd-analyze")
    if not sa:
        ok(True, "# SKIP systemd-analyze not installed")
        return
    with open(os.path.join(DEPLOY, "omote-server.service")) as f:
        unit = f.read()
    path = os.path.join(tmp, "omote-server.service")
    with open(path, "w") as f:
        f.write(unit.replace("/usr/local/bin/omote-server",
                             os.path.abspath(SERVER)))
    r = subprocess.run([sa, "verify", path], capture_output=True, text=True,
                       timeout=60)
    ok(r.returncode == 0 and not r.stderr.strip(),
       "systemd-analyze verify accepts the unit", r.stdout + r.stderr)
    r = subprocess.run([sa, "syscall-filter", "@system-service"],
                       capture_output=True, text=True, timeout=30)
    groups = r.stdout
    allowed = "@aio" in groups or "io_uring_setup" in groups
    ok("io_uring_setup io_uring_enter io_uring_register" in unit and
       (allowed or r.returncode != 0),
       "the unit's SystemCallFilter keeps io_uring", groups[:200])
    flags = re.search(r"^ExecStart=\S+ (.*?)$", unit.replace("\\\n", ""),
                      re.M | re.S).group(1).split()
    good, err = server_accepts(
        [os.path.join(DEPLOY, "omote.conf") if x.endswith("omote.conf")
         else x for x in flags if "%d" not in x and x != "--admin-token-file"])
    ok(good, "omote-server accepts the unit's flags", err)


def packages_of(paths):
    """{library path: Debian package}, one dpkg -S for all (usr-merged
    paths are asked both ways)."""
    ask = {}
    for p in paths:
        real = os.path.realpath(p)
        for q in (real, real.replace("/usr/lib/", "/lib/", 1)):
            ask[q] = p
    r = subprocess.run(["dpkg", "-S", *ask], capture_output=True, text=True)
    out = {}
    for line in r.stdout.splitlines():
        pkg, _, path = line.partition(": ")
        if path in ask:
            out[ask[path]] = pkg.split(":")[0]
    return out


async def test_runtime_packages():
    """Every library omote-server links comes from setup.sh --runtime's
    list (or libc6 and libgcc-s1, essential in every Debian image)."""
    if not shutil.which("readelf") or not shutil.which("dpkg"):
        ok(True, "# SKIP readelf or dpkg missing")
        return
    with open(os.path.join(DEPLOY, "setup.sh")) as f:
        m = re.search(r'^RUNTIME_PKGS="([^"]*)"', f.read(), re.M)
    runtime = set(m.group(1).split()) if m else set()
    needed = re.findall(r"\(NEEDED\).*\[(.*)\]", subprocess.run(
        ["readelf", "-d", SERVER], capture_output=True, text=True).stdout)
    where = {}
    for line in subprocess.run(["ldd", SERVER], capture_output=True,
                               text=True).stdout.splitlines():
        f = line.split()
        if len(f) >= 3 and f[1] == "=>":
            where[f[0]] = f[2]
    # Sanitizer runtimes belong to the CI build, not to a release.
    needed = [n for n in needed if not re.match(r"lib[a-z]*san\.", n)]
    pkgs = packages_of(where.get(lib, lib) for lib in needed)
    missing = [f"{lib} ({pkgs.get(where.get(lib, lib))})" for lib in needed
               if pkgs.get(where.get(lib, lib)) not in
               runtime | {"libc6", "libgcc-s1"}]
    ok(needed and not missing, "setup.sh --runtime installs every library "
       "omote-server links", ", ".join(missing) or str(needed))
    # lws loads its event-loop plugin (libev) with dlopen, which readelf
    # of the server does not show: the running server's maps do. The plugin
    # and what it links (libev4) must be runtime packages too.
    srv = Server(tmp=tmp, args=["--no-demo"])
    with open(f"/proc/{srv.proc.pid}/maps") as f:
        plugins = sorted({ln.split()[-1] for ln in f
                          if "libwebsockets-evlib" in ln})
    srv.stop()
    libs = list(plugins)
    for plugin in plugins:
        for lib in re.findall(r"\(NEEDED\).*\[(.*)\]", subprocess.run(
                ["readelf", "-d", plugin], capture_output=True,
                text=True).stdout):
            libs.append(where.get(lib) or os.path.join(
                os.path.dirname(plugin), lib))
    pkgs = packages_of(libs)
    missing = [f"{lib} ({pkgs.get(lib)})" for lib in libs
               if pkgs.get(lib) not in runtime | {"libc6", "libgcc-s1"}]
    ok(plugins and not missing, "setup.sh --runtime installs the lws "
       "event-loop plugin omote-server loads, and what it links",
       ", ".join(missing) or str(libs))


try:
    run([test_yaml, test_statefulset, test_haproxy_configs,
         test_systemd_unit, test_runtime_packages])
finally:
    shutil.rmtree(tmp, ignore_errors=True)
