# basplan on Kubernetes: two replicas on one PostgreSQL (not included: use the site's
# managed database or operator), a Service in front, the token and the database URL in a
# Secret. Written and reviewed, not applied (no cluster on the development machines).
#
#   kubectl create secret generic basplan \
#     --from-literal=token=… --from-literal=store=postgres://user:password@host:5432/basplan
#   kubectl apply -f deploy/kubernetes/basplan.yaml
#
# The Secret below documents the keys; prefer creating it as above to committing values.
apiVersion: v1
kind: Secret
metadata:
  name: basplan
type: Opaque
stringData:
  token: change-me
  store: postgres://basplan:change-me@postgres:5432/basplan
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: basplan
  labels: { app: basplan }
spec:
  replicas: 2
  selector:
    matchLabels: { app: basplan }
  template:
    metadata:
      labels: { app: basplan }
    spec:
      # The server finishes open requests within its 10 s grace after SIGTERM and sends
      # open streams `abort` (`shutdown`); gateways resume on another replica.
      terminationGracePeriodSeconds: 20
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
      containers:
        - name: basplan
          image: basplan:latest
          args: ["serve"]
          ports:
            - { name: http, containerPort: 8080 }
          env:
            - { name: BASPLAN_BIND, value: "0.0.0.0:8080" }
            - { name: BASPLAN_LOG_FORMAT, value: json }
            - name: BASPLAN_TOKEN
              valueFrom: { secretKeyRef: { name: basplan, key: token } }
            - name: BASPLAN_STORE
              valueFrom: { secretKeyRef: { name: basplan, key: store } }
          # Liveness: the process answers. Readiness: a solve would be accepted and the
          # database answers (503 otherwise), so the Service stops sending it requests.
          livenessProbe:
            httpGet: { path: /healthz, port: http }
            periodSeconds: 10
            failureThreshold: 3
          readinessProbe:
            httpGet: { path: /readyz, port: http }
            periodSeconds: 5
            failureThreshold: 2
          resources:
            requests: { cpu: "2", memory: 512Mi }
            limits: { memory: 2Gi }
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
---
apiVersion: v1
kind: Service
metadata:
  name: basplan
spec:
  selector: { app: basplan }
  ports:
    - { name: http, port: 80, targetPort: http }
