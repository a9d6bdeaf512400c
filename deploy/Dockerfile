# motiondb in a container: motiondbd (the gRPC daemon) plus the motiondb CLI.
#
#   docker build -f deploy/Dockerfile -t motiondb .          (from the project folder)
#   docker run -p 50051:50051 -p 9464:9464 -v motiondb-data:/var/lib/motiondb motiondb
#
# Two stages on Debian bookworm. The build stage installs the build dependencies with the same
# script the README uses (scripts/install-deps.sh) and builds with the README's cmake commands;
# the runtime stage holds only the runtime libraries, the two binaries and the config, and runs
# as an unprivileged user. tests/deploy/deploy_test.py checks these facts (it cannot run Docker).

# ---- build ------------------------------------------------------------------------------------
FROM debian:bookworm AS build
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# The README's build: cmake -S . -B build && cmake --build build (tests not built in the image).
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMOTIONDB_BUILD_TESTS=OFF \
 && cmake --build build -j "$(nproc)" --target motiondbd motiondb \
 && strip build/bin/motiondbd build/bin/motiondb

# ---- runtime ----------------------------------------------------------------------------------
FROM debian:bookworm-slim AS runtime
# Runtime libraries only (what `ldd build/bin/motiondbd build/bin/motiondb` resolves to; libpq5
# for the PostgreSQL backend, deploy/compose);
# fonts for the text in `motiondb plot` pictures.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libgrpc29 libprotobuf32 libsqlite3-0 libssl3 libspdlog1.10 libfmt9 \
      libcairo2 libcpp-httplib0.11 libpq5 libhwy1 liburing2 fonts-dejavu-core ca-certificates \
 && rm -rf /var/lib/apt/lists/*
RUN groupadd --system --gid 10001 motiondb \
 && useradd --system --uid 10001 --gid motiondb --home-dir /var/lib/motiondb \
      --shell /usr/sbin/nologin motiondb \
 && install -d -o motiondb -g motiondb -m 0750 /var/lib/motiondb
COPY --from=build /src/build/bin/motiondbd /src/build/bin/motiondb /usr/local/bin/
# The container's settings (all interfaces, JSON logs, metrics on 9464, plain gRPC behind a
# TLS-terminating front): a file, so a mounted one (the k8s ConfigMap) replaces it whole.
# MOTIONDB_* variables (docker run -e) still override single keys.
COPY deploy/config/motiondbd.container.json /etc/motiondb/motiondbd.json
ENV MOTIONDB_CONFIG=/etc/motiondb/motiondbd.json
USER motiondb:motiondb
WORKDIR /var/lib/motiondb
VOLUME ["/var/lib/motiondb"]
EXPOSE 50051 9464
# The standard gRPC health service (grpc.health.v1.Health), asked by the CLI.
HEALTHCHECK --interval=15s --timeout=5s --start-period=10s --retries=3 \
  CMD ["motiondb", "--server", "127.0.0.1:50051", "health", "--timeout", "3"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["motiondbd"]
