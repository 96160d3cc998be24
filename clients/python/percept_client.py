"""A small Python client of perceptd, the percept perception service.

It uses the stubs that the build generates from proto/percept/v1 with
Debian's protoc and grpc_python_plugin (into <build>/python). They are found
through the environment variable PERCEPT_PY_STUBS, else in build/python of
this repository. Needs python3-grpcio, python3-protobuf and python3-numpy.

    client = PerceptClient("127.0.0.1:50051")
    client.health()                       # "SERVING"
    client.list_models()                  # [ModelInfo, ...]
    result = client.label("demo", read_pcd("scan.pcd").xyz())
    result.labels, result.confidence, result.class_names
"""

import os
import sys
from dataclasses import dataclass, field

import grpc
import numpy as np
from google.protobuf import wrappers_pb2

_REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.environ.get("PERCEPT_PY_STUBS", os.path.join(_REPO, "build", "python")))

from percept.v1 import cloud_pb2, perception_pb2, perception_pb2_grpc  # noqa: E402

# grpc.health.v1 HealthCheckRequest {string service = 1} and
# HealthCheckResponse {ServingStatus status = 1} share the wire form of these
# wrappers, so no copy of health.proto is needed.
_HEALTH_METHOD = "/grpc.health.v1.Health/Check"
_SERVING_STATUS = {0: "UNKNOWN", 1: "SERVING", 2: "NOT_SERVING", 3: "SERVICE_UNKNOWN"}


@dataclass
class LabelResult:
    labels: np.ndarray      # int32 class index per point, -1 where unlabeled
    confidence: np.ndarray  # float32 per point in [0, 1]
    class_names: list
    model: object           # percept.v1.ModelInfo of the version used


class PerceptClient:
    """A connection to perceptd. Methods raise grpc.RpcError on failure."""

    def __init__(self, address="127.0.0.1:50051", timeout=30.0):
        options = [("grpc.max_receive_message_length", -1),
                   ("grpc.max_send_message_length", -1)]
        self.channel = grpc.insecure_channel(address, options=options)
        self.stub = perception_pb2_grpc.PerceptionStub(self.channel)
        self.timeout = timeout
        self._health = self.channel.unary_unary(
            _HEALTH_METHOD,
            request_serializer=wrappers_pb2.StringValue.SerializeToString,
            response_deserializer=wrappers_pb2.Int32Value.FromString)

    def close(self):
        self.channel.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def health(self, service=""):
        """The ServingStatus name of `service` ("" = the whole server)."""
        response = self._health(wrappers_pb2.StringValue(value=service), timeout=self.timeout)
        return _SERVING_STATUS.get(response.value, "UNKNOWN")

    def list_models(self, all_versions=False):
        request = perception_pb2.ListModelsRequest(all_versions=all_versions)
        return list(self.stub.ListModels(request, timeout=self.timeout).models)

    def label(self, model, points, version=0, timeout=600.0):
        """Labels an (N, 3) array of x y z (metres) with model NAME[:VERSION]."""
        name, _, pinned = model.partition(":")
        request = perception_pb2.LabelRequest(
            model=perception_pb2.ModelRef(name=name, version=int(pinned or version)),
            cloud=cloud_pb2.CloudSource(cloud=points_to_cloud(points)))
        response = self.stub.Label(request, timeout=timeout)
        return LabelResult(np.array(response.labels, dtype=np.int32),
                           np.array(response.confidence, dtype=np.float32),
                           list(response.class_names), response.model)


def points_to_cloud(points):
    """An unorganized percept.v1.PointCloud with float32 x y z."""
    xyz = np.ascontiguousarray(np.asarray(points, dtype="<f4").reshape(-1, 3))
    fields = [cloud_pb2.PointField(name=n, offset=4 * i, datatype=cloud_pb2.PointField.FLOAT32,
                                   count=1) for i, n in enumerate("xyz")]
    return cloud_pb2.PointCloud(height=1, width=len(xyz), fields=fields, point_step=12,
                                row_step=12 * len(xyz), data=xyz.tobytes(),
                                is_dense=bool(np.isfinite(xyz).all()))


@dataclass
class Pcd:
    """A PCD file's points: one numpy array per field (2-D when count > 1)."""
    width: int
    height: int
    fields: dict = field(default_factory=dict)

    def xyz(self):
        return np.stack([self.fields[c].astype(np.float32) for c in "xyz"], axis=1)


_PCD_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4",
              ("I", 8): "<i8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4", ("U", 8): "<u8"}


def read_pcd(path):
    """Reads a PCD file (ascii, binary or binary_compressed) into a Pcd."""
    with open(path, "rb") as f:
        blob = f.read()
    header, offset = {}, 0
    while True:
        end = blob.index(b"\n", offset)
        line = blob[offset:end].decode("ascii").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        header[key.upper()] = values
        if key.upper() == "DATA":
            break
    names = header["FIELDS"]
    counts = [int(c) for c in header.get("COUNT", ["1"] * len(names))]
    types = [_PCD_TYPES[(t, int(s))] for t, s in zip(header["TYPE"], header["SIZE"])]
    width, height = int(header["WIDTH"][0]), int(header.get("HEIGHT", ["1"])[0])
    n = int(header.get("POINTS", [width * height])[0])
    dtype = np.dtype([(name, t, (c,)) if c > 1 else (name, t)
                      for name, t, c in zip(names, types, counts)])
    encoding = header["DATA"][0].lower()
    if encoding == "ascii":
        text = np.loadtxt(blob[offset:].decode("ascii").splitlines(), dtype=np.float64, ndmin=2)
        columns = np.split(text[:n], np.cumsum(counts)[:-1], axis=1)
        fields = {name: col.astype(t).squeeze(1) if c == 1 else col.astype(t)
                  for name, t, c, col in zip(names, types, counts, columns)}
    elif encoding == "binary":
        points = np.frombuffer(blob, dtype=dtype, count=n, offset=offset)
        fields = {name: points[name].copy() for name in names}
    elif encoding == "binary_compressed":
        compressed, size = np.frombuffer(blob, dtype="<u4", count=2, offset=offset)
        raw = _lzf_decompress(blob[offset + 8:offset + 8 + int(compressed)], int(size))
        fields, start = {}, 0
        for name, t, c in zip(names, types, counts):
            column = np.frombuffer(raw, dtype=t, count=n * c, offset=start)
            fields[name] = column.reshape(n, c) if c > 1 else column.copy()
            start += n * c * np.dtype(t).itemsize
    else:
        raise ValueError(f"{path}: unknown PCD DATA encoding {encoding!r}")
    return Pcd(width, height, fields)


def _lzf_decompress(data, size):
    """LZF (liblzf) decompression, as PCD's binary_compressed uses."""
    out, i = bytearray(), 0
    while i < len(data):
        ctrl = data[i]
        i += 1
        if ctrl < 32:
            out += data[i:i + ctrl + 1]
            i += ctrl + 1
            continue
        length = ctrl >> 5
        if length == 7:
            length += data[i]
            i += 1
        ref = len(out) - ((ctrl & 0x1F) << 8) - data[i] - 1
        i += 1
        length += 2
        if ref < 0:
            raise ValueError("corrupt LZF data: back-reference before the start")
        if ref + length <= len(out):
            out += out[ref:ref + length]
        else:
            for k in range(length):
                out.append(out[ref + k])
    if len(out) != size:
        raise ValueError(f"corrupt LZF data: {len(out)} bytes, expected {size}")
    return bytes(out)
