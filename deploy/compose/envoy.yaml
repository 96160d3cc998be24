# Envoy in front of the three perceptd replicas of deploy/compose.yaml:
# HTTP/2 to the upstreams, per-request round robin, gRPC health checks on
# grpc.health.v1 (service "percept.v1.Perception"), retries of idempotent
# calls that failed with UNAVAILABLE on another replica.
admin:
  address: {socket_address: {address: 0.0.0.0, port_value: 9901}}
static_resources:
  listeners:
    - name: grpc
      address: {socket_address: {address: 0.0.0.0, port_value: 50051}}
      filter_chains:
        - filters:
            - name: envoy.filters.network.http_connection_manager
              typed_config:
                "@type": type.googleapis.com/envoy.extensions.filters.network.http_connection_manager.v3.HttpConnectionManager
                stat_prefix: grpc
                codec_type: AUTO
                stream_idle_timeout: 0s
                route_config:
                  virtual_hosts:
                    - name: perceptd
                      domains: ["*"]
                      routes:
                        - match: {prefix: "/"}
                          route:
                            cluster: perceptd
                            timeout: 0s
                            retry_policy:
                              retry_on: unavailable
                              num_retries: 3
                http_filters:
                  - name: envoy.filters.http.router
                    typed_config:
                      "@type": type.googleapis.com/envoy.extensions.filters.http.router.v3.Router
  clusters:
    - name: perceptd
      type: STRICT_DNS
      lb_policy: ROUND_ROBIN
      typed_extension_protocol_options:
        envoy.extensions.upstreams.http.v3.HttpProtocolOptions:
          "@type": type.googleapis.com/envoy.extensions.upstreams.http.v3.HttpProtocolOptions
          explicit_http_config: {http2_protocol_options: {}}
      health_checks:
        - timeout: 2s
          interval: 5s
          unhealthy_threshold: 2
          healthy_threshold: 1
          grpc_health_check: {service_name: "percept.v1.Perception"}
      load_assignment:
        cluster_name: perceptd
        endpoints:
          - lb_endpoints:
              - endpoint: {address: {socket_address: {address: perceptd-1, port_value: 50051}}}
              - endpoint: {address: {socket_address: {address: perceptd-2, port_value: 50051}}}
              - endpoint: {address: {socket_address: {address: perceptd-3, port_value: 50051}}}
