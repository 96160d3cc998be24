# Three perceptd replicas sharing one model store, behind Envoy's gRPC load
# balancing (round robin over HTTP/2, active gRPC health checks).
#   docker compose -f deploy/compose.yaml up --build
#   percept --server 127.0.0.1:50051 health
# A model trained through any replica (percept train ... --wait) is served by
# all three within --store-poll-s (2 s) plus its load time, no restarts.
name: percept
services:
  perceptd-1: &perceptd
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: percept:latest
    command: ["--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9090",
              "--model-store", "/var/lib/percept", "--jobs-dir", "/var/lib/percept-jobs",
              "--data-root", "/data", "--store-poll-s", "2"]
    volumes:
      - models:/var/lib/percept
      - ../../shared/data:/data:ro
    healthcheck:
      test: ["CMD", "percept", "--server", "127.0.0.1:50051", "health"]
      interval: 5s
      timeout: 3s
      retries: 10
    restart: unless-stopped
  perceptd-2: *perceptd
  perceptd-3: *perceptd
  envoy:
    image: envoyproxy/envoy:v1.29-latest
    command: ["envoy", "-c", "/etc/envoy/envoy.yaml"]
    volumes:
      - ./compose/envoy.yaml:/etc/envoy/envoy.yaml:ro
    ports:
      - "127.0.0.1:50051:50051"
      - "127.0.0.1:9901:9901"
    depends_on: [perceptd-1, perceptd-2, perceptd-3]
volumes:
  models: {}
