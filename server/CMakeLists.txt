# perceptd: the gRPC service. Handlers convert and call core/.
