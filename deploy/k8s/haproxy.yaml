# HAProxy in front of the omote StatefulSet: the public entry point. Same
# routing as deploy/haproxy.cfg (read its comments): a consistent hash of
# the /v1/avatars/<id> path picks the pod, so an avatar's publisher and
# viewers meet; the pods are named explicitly, with fixed ids, so that
# every HAProxy replica builds the same ring. The names assume namespace
# "omote" and cluster domain "cluster.local" (HAProxy's resolver does not
# apply resolv.conf search domains).
apiVersion: v1
kind: ConfigMap
metadata:
  name: omote-haproxy
  labels:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: haproxy
data:
  haproxy.cfg: |
    global
    	maxconn 20000
    	log stdout format raw local0 info

    resolvers cluster
    	parse-resolv-conf
    	hold valid 10s

    defaults
    	mode http
    	log global
    	option httplog
    	option dontlognull
    	timeout connect 3s
    	timeout client 30s
    	timeout server 30s
    	timeout http-request 10s
    	timeout http-keep-alive 10s
    	timeout tunnel 1h
    	timeout client-fin 5s
    	timeout server-fin 5s
    	retries 2
    	option redispatch 1

    frontend omote
    	bind :8000
    	acl public_path path -m reg ^/(v1/[A-Za-z0-9_/-]*|healthz|([A-Za-z0-9_-][A-Za-z0-9_.-]*/)*[A-Za-z0-9_-][A-Za-z0-9_.-]*[.][A-Za-z0-9]+)?$
    	http-request deny deny_status 404 unless public_path
    	default_backend omote

    backend omote
    	balance uri path-only
    	hash-type consistent
    	option httpchk
    	http-check send meth GET uri /healthz
    	http-check expect status 200
    	default-server check inter 1s fall 2 rise 2 on-marked-down shutdown-sessions resolvers cluster init-addr last,libc,none
    	server omote-0 omote-0.omote-server.omote.svc.cluster.local:8080 id 1
    	server omote-1 omote-1.omote-server.omote.svc.cluster.local:8080 id 2
    	server omote-2 omote-2.omote-server.omote.svc.cluster.local:8080 id 3

    frontend stats
    	bind :8404
    	monitor-uri /healthz
    	http-request use-service prometheus-exporter if { path /metrics }
    	stats enable
    	stats uri /stats
    	stats refresh 10s
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: omote-haproxy
  labels:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: haproxy
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: omote
      app.kubernetes.io/component: haproxy
  template:
    metadata:
      labels:
        app.kubernetes.io/name: omote
        app.kubernetes.io/component: haproxy
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8404"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 99
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: haproxy
          # The 2.6 LTS branch, as in Debian 12.
          image: docker.io/library/haproxy:2.6
          args: ["-f", "/usr/local/etc/haproxy/haproxy.cfg", "-db"]
          ports:
            - name: public
              containerPort: 8000
            - name: stats
              containerPort: 8404
          readinessProbe:
            httpGet:
              path: /healthz
              port: stats
            periodSeconds: 5
          livenessProbe:
            httpGet:
              path: /healthz
              port: stats
            periodSeconds: 10
          resources:
            requests:
              cpu: 250m
              memory: 128Mi
            limits:
              memory: 512Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: config
              mountPath: /usr/local/etc/haproxy
              readOnly: true
      volumes:
        - name: config
          configMap:
            name: omote-haproxy
---
# The public Service: WebSockets and the web client. /metrics is refused at
# the frontend; the stats port stays inside the cluster.
apiVersion: v1
kind: Service
metadata:
  name: omote
  labels:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: haproxy
spec:
  type: LoadBalancer
  selector:
    app.kubernetes.io/name: omote
    app.kubernetes.io/component: haproxy
  ports:
    - name: http
      port: 80
      targetPort: public
