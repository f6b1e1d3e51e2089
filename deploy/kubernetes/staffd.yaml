# One staffd Deployment and Service per spacecraft stream (deploy/kubernetes, docs/deployment.md).
# Each pod runs the image of deploy/container/Dockerfile with the ConfigMap staffd-sc{N} (generated
# by kustomization.yaml from config/staffd-sc{N}.textproto) enabling that one spacecraft.
# One replica and the Recreate strategy: two pods of one stream would split its input between them
# and publish twice.
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: staffd-sc1
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "1"}
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "1"}
  template:
    metadata:
      labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "1"}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      # SIGTERM: staffd stops ingest, flushes the pipelines and publishes (output.linger_s 2 s).
      terminationGracePeriodSeconds: 30
      containers:
        - name: staffd
          image: staff-sc/staffd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/staff/conf.d/staffd.textproto"]
          ports:
            - {name: packets-in, containerPort: 5555, protocol: TCP}
            - {name: topics-out, containerPort: 5556, protocol: TCP}
            - {name: metrics, containerPort: 9464, protocol: TCP}
          livenessProbe:
            httpGet: {path: /healthz, port: metrics}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet: {path: /readyz, port: metrics}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            httpGet: {path: /healthz, port: metrics}
            periodSeconds: 2
            failureThreshold: 30
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: config, mountPath: /etc/staff/conf.d, readOnly: true}
            - {name: state, mountPath: /var/lib/staff}
      volumes:
        - name: config
          configMap: {name: staffd-sc1}
        # Input journal and state (issue 8). emptyDir survives container restarts, not rescheduling:
        # use a PersistentVolumeClaim where a restart must re-prime from the journal on any node.
        - name: state
          emptyDir: {sizeLimit: 2Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: staffd-sc1
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "1"}
spec:
  selector: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "1"}
  ports:
    - {name: packets-in, port: 5555, targetPort: packets-in, protocol: TCP}
    - {name: topics-out, port: 5556, targetPort: topics-out, protocol: TCP}
    - {name: metrics, port: 9464, targetPort: metrics, protocol: TCP}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: staffd-sc2
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "2"}
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "2"}
  template:
    metadata:
      labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "2"}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      # SIGTERM: staffd stops ingest, flushes the pipelines and publishes (output.linger_s 2 s).
      terminationGracePeriodSeconds: 30
      containers:
        - name: staffd
          image: staff-sc/staffd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/staff/conf.d/staffd.textproto"]
          ports:
            - {name: packets-in, containerPort: 5555, protocol: TCP}
            - {name: topics-out, containerPort: 5556, protocol: TCP}
            - {name: metrics, containerPort: 9464, protocol: TCP}
          livenessProbe:
            httpGet: {path: /healthz, port: metrics}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet: {path: /readyz, port: metrics}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            httpGet: {path: /healthz, port: metrics}
            periodSeconds: 2
            failureThreshold: 30
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: config, mountPath: /etc/staff/conf.d, readOnly: true}
            - {name: state, mountPath: /var/lib/staff}
      volumes:
        - name: config
          configMap: {name: staffd-sc2}
        # Input journal and state (issue 8). emptyDir survives container restarts, not rescheduling:
        # use a PersistentVolumeClaim where a restart must re-prime from the journal on any node.
        - name: state
          emptyDir: {sizeLimit: 2Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: staffd-sc2
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "2"}
spec:
  selector: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "2"}
  ports:
    - {name: packets-in, port: 5555, targetPort: packets-in, protocol: TCP}
    - {name: topics-out, port: 5556, targetPort: topics-out, protocol: TCP}
    - {name: metrics, port: 9464, targetPort: metrics, protocol: TCP}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: staffd-sc3
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "3"}
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "3"}
  template:
    metadata:
      labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "3"}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      # SIGTERM: staffd stops ingest, flushes the pipelines and publishes (output.linger_s 2 s).
      terminationGracePeriodSeconds: 30
      containers:
        - name: staffd
          image: staff-sc/staffd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/staff/conf.d/staffd.textproto"]
          ports:
            - {name: packets-in, containerPort: 5555, protocol: TCP}
            - {name: topics-out, containerPort: 5556, protocol: TCP}
            - {name: metrics, containerPort: 9464, protocol: TCP}
          livenessProbe:
            httpGet: {path: /healthz, port: metrics}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet: {path: /readyz, port: metrics}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            httpGet: {path: /healthz, port: metrics}
            periodSeconds: 2
            failureThreshold: 30
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: config, mountPath: /etc/staff/conf.d, readOnly: true}
            - {name: state, mountPath: /var/lib/staff}
      volumes:
        - name: config
          configMap: {name: staffd-sc3}
        # Input journal and state (issue 8). emptyDir survives container restarts, not rescheduling:
        # use a PersistentVolumeClaim where a restart must re-prime from the journal on any node.
        - name: state
          emptyDir: {sizeLimit: 2Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: staffd-sc3
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "3"}
spec:
  selector: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "3"}
  ports:
    - {name: packets-in, port: 5555, targetPort: packets-in, protocol: TCP}
    - {name: topics-out, port: 5556, targetPort: topics-out, protocol: TCP}
    - {name: metrics, port: 9464, targetPort: metrics, protocol: TCP}
---
apiVersion: apps/v1
kind: Deployment
metadata:
  name: staffd-sc4
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "4"}
spec:
  replicas: 1
  strategy:
    type: Recreate
  selector:
    matchLabels: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "4"}
  template:
    metadata:
      labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "4"}
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile: {type: RuntimeDefault}
      # SIGTERM: staffd stops ingest, flushes the pipelines and publishes (output.linger_s 2 s).
      terminationGracePeriodSeconds: 30
      containers:
        - name: staffd
          image: staff-sc/staffd:0.1.0
          imagePullPolicy: IfNotPresent
          args: ["--config", "/etc/staff/conf.d/staffd.textproto"]
          ports:
            - {name: packets-in, containerPort: 5555, protocol: TCP}
            - {name: topics-out, containerPort: 5556, protocol: TCP}
            - {name: metrics, containerPort: 9464, protocol: TCP}
          livenessProbe:
            httpGet: {path: /healthz, port: metrics}
            initialDelaySeconds: 10
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          readinessProbe:
            httpGet: {path: /readyz, port: metrics}
            periodSeconds: 5
            timeoutSeconds: 3
            failureThreshold: 2
          startupProbe:
            httpGet: {path: /healthz, port: metrics}
            periodSeconds: 2
            failureThreshold: 30
          resources:
            requests: {cpu: 250m, memory: 128Mi}
            limits: {cpu: "1", memory: 512Mi}
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities: {drop: [ALL]}
          volumeMounts:
            - {name: config, mountPath: /etc/staff/conf.d, readOnly: true}
            - {name: state, mountPath: /var/lib/staff}
      volumes:
        - name: config
          configMap: {name: staffd-sc4}
        # Input journal and state (issue 8). emptyDir survives container restarts, not rescheduling:
        # use a PersistentVolumeClaim where a restart must re-prime from the journal on any node.
        - name: state
          emptyDir: {sizeLimit: 2Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: staffd-sc4
  labels: {app.kubernetes.io/name: staffd, app.kubernetes.io/part-of: staff-sc, staff-sc/spacecraft: "4"}
spec:
  selector: {app.kubernetes.io/name: staffd, staff-sc/spacecraft: "4"}
  ports:
    - {name: packets-in, port: 5555, targetPort: packets-in, protocol: TCP}
    - {name: topics-out, port: 5556, targetPort: topics-out, protocol: TCP}
    - {name: metrics, port: 9464, targetPort: metrics, protocol: TCP}
