#!/usr/bin/python3
"""Checks perceptd's health, lists its models and labels a PCD file.

    PERCEPT_PY_STUBS=build/python /usr/bin/python3 clients/python/example.py \
        --server 127.0.0.1:50051 --model demo scan.pcd
"""

import argparse
import os
import sys

import grpc
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from percept_client import PerceptClient, read_pcd  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--server", default=os.environ.get("PERCEPT_SERVER", "127.0.0.1:50051"))
    parser.add_argument("--model", help="NAME[:VERSION]; default the first listed model")
    parser.add_argument("file", help="PCD file with x y z fields")
    args = parser.parse_args()

    with PerceptClient(args.server) as client:
        try:
            print(f"health: {client.health()}")
            models = client.list_models()
            print(f"models: {len(models)}")
            for m in models:
                print(f"  {m.name}:{m.version} classes={','.join(m.class_names)}")
            if not args.model and not models:
                sys.exit("error: the server has no model to label with")
            model = args.model or models[0].name
            pcd = read_pcd(args.file)
            result = client.label(model, pcd.xyz())
        except grpc.RpcError as e:
            sys.exit(f"error: {e.code().name}: {e.details()}")

    print(f"labeled {len(result.labels)} points of {args.file} with "
          f"{result.model.name}:{result.model.version}")
    counts = np.bincount(result.labels[result.labels >= 0], minlength=len(result.class_names))
    for name, count in zip(result.class_names, counts):
        print(f"  {name:<16} {count}")
    print(f"mean confidence: {float(result.confidence.mean()):.3f}")


if __name__ == "__main__":
    main()
