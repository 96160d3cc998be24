# perceptd on Debian 12: builds with the project's one installer, then runs
# as an unprivileged user. Build from the repository root:
#   docker build -f deploy/Dockerfile -t percept:latest .
# Ports: 50051 gRPC (percept.v1.Perception, grpc.health.v1), 9090 HTTP
# (/metrics, /healthz, /readyz). The model store is /var/lib/percept.
FROM debian:12 AS build
WORKDIR /src
COPY . .
RUN bash deploy/install-deps.sh \
 && cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DPERCEPT_BUILD_TESTS=OFF \
 && cmake --build /build --target perceptd percept

FROM debian:12
# The runtime libraries of what perceptd and percept link (the -dev packages
# of install-deps.sh pull them in; the runtime image needs only these).
COPY deploy/install-deps.sh /tmp/install-deps.sh
RUN bash /tmp/install-deps.sh && rm /tmp/install-deps.sh \
 && useradd --system --uid 10001 --home-dir /var/lib/percept percept \
 && mkdir -p /var/lib/percept /var/lib/percept-jobs /data \
 && chown percept /var/lib/percept /var/lib/percept-jobs
COPY --from=build /build/bin/perceptd /build/bin/percept /usr/local/bin/
COPY clients/service_config.json /usr/share/percept/service_config.json
USER percept
EXPOSE 50051 9090
VOLUME ["/var/lib/percept"]
ENTRYPOINT ["/usr/local/bin/perceptd"]
CMD ["--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9090", \
     "--model-store", "/var/lib/percept", "--jobs-dir", "/var/lib/percept-jobs", \
     "--data-root", "/data", "--store-poll-s", "2"]
