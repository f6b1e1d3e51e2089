# staffd container image: Debian 12, multi-stage (docs/deployment.md).
#   docker build -f deploy/container/Dockerfile -t staff-sc/staffd .      (from the repository root)
#   docker run --rm -p 5555:5555 -p 5556:5556 -p 9464:9464 staff-sc/staffd
# Not built on the development machine (no Docker daemon there); tests/deploy checks this file's
# runtime package list against the libraries the built binaries link.

# ---- build: the same Debian packages as a developer machine (deploy/dev.sh PACKAGES) ----------
FROM debian:12 AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
COPY deploy/dev.sh deploy/dev.sh
RUN deploy/dev.sh deps && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTAFF_WERROR=ON \
          -DSTAFF_TESTS=OFF -DSTAFF_BENCH=OFF \
 && ninja -C /build staffd staff staff-net

# ---- runtime: shared libraries only, a non-root user, the configuration -----------------------
FROM debian:12-slim AS runtime
# Runtime libraries of staffd, staff and staff-net (tests/deploy/check_container.py keeps this
# list complete), and curl for the HEALTHCHECK.
ARG RUNTIME_PACKAGES="libzmq5 libprotobuf32 libfftw3-double3 liberfa1 libprometheus-cpp-core1.0 libnetcdf19 libsystemd0 curl"
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends ${RUNTIME_PACKAGES} \
 && rm -rf /var/lib/apt/lists/*
# A fixed numeric uid/gid, so that Kubernetes' runAsNonRoot can check it.
RUN groupadd --system --gid 10001 staff \
 && useradd --system --uid 10001 --gid staff --home-dir /var/lib/staff --shell /usr/sbin/nologin staff \
 && install -d -o staff -g staff -m 0750 /var/lib/staff
COPY --from=build /build/services/staffd /build/services/staff /build/services/staff-net /usr/local/bin/
# config/ (transfer-function tables and the default configuration), then the container's
# configuration over the default one: it binds on all interfaces inside the container.
COPY config/ /etc/staff/
COPY deploy/container/staffd.textproto /etc/staff/staffd.textproto
COPY deploy/kubernetes/reprocess-day.sh /usr/local/bin/staff-reprocess-day
USER 10001:10001
WORKDIR /var/lib/staff
# 5555 raw packets in (PULL), 5556 published topics (XPUB), 9464 /metrics /healthz /readyz.
EXPOSE 5555/tcp 5556/tcp 9464/tcp
HEALTHCHECK --interval=30s --timeout=3s --start-period=30s --retries=3 \
  CMD curl -fsS http://127.0.0.1:9464/healthz || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/staffd"]
CMD ["--config", "/etc/staff/staffd.textproto"]
