# omote-server on Kubernetes: a StatefulSet (stable pod names, so HAProxy's
# hash ring names the same instances on every HAProxy replica) whose pods all
# mount the one ReadWriteMany store, read the admin token from a Secret file
# and their settings from a ConfigMap (--config), and answer /healthz.
#
# Sizing (resources below), from `meson test -C build --benchmark
# deploy-footprint` (tests/integration/bench_footprint.py: the synthetic test
# head, one worker, OPENBLAS_NUM_THREADS=1, one FRAME and one MESH viewer) on
# the 2-core development machine at a load average of 3 (other jobs), so
# times are pessimistic:
#   512 x 450 (the thesis's Cyberware grid): enrolment 71 ms, +16 MiB
#   resident for the avatar; its first FRAME viewer builds the full-grid warp
#   (RSS 99 MiB with both viewers, dropped frame-idle after the last FRAME
#   viewer), 10 ms of synthesis and coding per frame; 512 x 112: +4 MiB,
#   2.5 ms per frame. MESH and BASIS viewers alone cost ~12 KB each.
# So an avatar with FRAME viewers animating at 30 fps wants a third of a
# core; with fewer, latest-wins lowers its frame rate rather than queueing.
# The pod below (4 workers) is sized for ~40 loaded avatars of which a dozen
# have FRAME viewers; the memory limit is twice the request because an
# instance takes over the avatars of a failed one. Re-measure with your
# scans and adjust workers.
apiVersion: v1
kind: ConfigMap
metadata:
  name: omote-config
  labels:
    app.kubernetes.io/name: omote
data:
  # Keys are omote-server's long flags (deploy/omote.conf). --listen, --port
  # and --store come from the image's entrypoint and override the file.
  omote.conf: |
    workers = 4
    no-demo = true
    # Every pod shares the store: load an avatar when HAProxy routes it
    # here, drop it ten minutes after its last session.
    load-on-demand = true
    unload-idle = 600
    max-connections = 8192
    max-viewers = 4096
    idle-timeout = 30
    write-timeout = 10000
    fps = 30
---
# Headless: gives each pod the DNS name omote-N.omote-server.omote.svc.
# HAProxy resolves those and runs its own /healthz checks, so pods are
# published before they are ready.
apiVersion: v1
kind: Service
metadata:
  name: omote-server
  labels:
    app.kubernetes.io/name: omote
spec:
  clusterIP: None
  publishNotReadyAddresses: true
  selector:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: server
  ports:
    - name: http
      port: 8080
      targetPort: http
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: omote
  labels:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: server
spec:
  serviceName: omote-server
  # Keep in step with the server lines of haproxy.yaml.
  replicas: 3
  podManagementPolicy: Parallel
  selector:
    matchLabels:
      app.kubernetes.io/name: omote
      app.kubernetes.io/component: server
  template:
    metadata:
      labels:
        app.kubernetes.io/name: omote
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # SIGTERM: /healthz turns 503, sessions get SHUTTING_DOWN within 0.5 s.
      terminationGracePeriodSeconds: 15
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        # RuntimeDefault refuses io_uring with containerd >= 1.7.x; the
        # store then logs it once and uses plain syscalls (same guarantees).
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: omote-server
          # Built from deploy/Containerfile; push it to your registry.
          image: registry.example/omote-server:0.1.0
          args:
            - --config
            - /etc/omote/omote.conf
            - --admin-token-file
            - /run/secrets/omote/admin-token
          env:
            - name: OPENBLAS_NUM_THREADS
              value: "1"
          ports:
            - name: http
              containerPort: 8080
          readinessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 5
            failureThreshold: 2
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            initialDelaySeconds: 10
            periodSeconds: 10
            failureThreshold: 3
          resources:
            requests:
              cpu: "4"
              memory: 4Gi
            limits:
              # No CPU limit: throttling shows up as frame latency.
              memory: 8Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: store
              mountPath: /var/lib/omote
            - name: config
              mountPath: /etc/omote
              readOnly: true
            - name: admin
              mountPath: /run/secrets/omote
              readOnly: true
      volumes:
        - name: store
          persistentVolumeClaim:
            claimName: omote-store
        - name: config
          configMap:
            name: omote-config
        - name: admin
          secret:
            secretName: omote-admin
            defaultMode: 0400
---
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: omote
spec:
  maxUnavailable: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: omote
      app.kubernetes.io/component: server
