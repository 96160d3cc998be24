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
    upload = client.upload(big_points)    # clouds over 64 MiB, by streaming
    client.label("demo", None, upload_id=upload.upload_id)

Channels use clients/service_config.json (retries on UNAVAILABLE for the
idempotent RPCs, round-robin over every address of the target) and
keepalive pings every 20 s, as the percept CLI does.
"""

import hashlib
import os
import sys
from dataclasses import dataclass, field

import grpc
import numpy as np
from google.protobuf import wrappers_pb2

_REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.environ.get("PERCEPT_PY_STUBS", os.path.join(_REPO, "build", "python")))

_SERVICE_CONFIG = os.path.join(_REPO, "clients", "service_config.json")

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

    def __init__(self, address="127.0.0.1:50051", timeout=30.0, tls_ca=None, tls_cert=None,
                 tls_key=None, token=None):
        """address: host:port, dns:///host:port or ipv4:a:p1,b:p2 (round-robin).

        tls_ca (PEM file) turns on TLS; tls_cert/tls_key add a client
        certificate (mutual TLS); token is sent as "authorization: Bearer".
        Each defaults to PERCEPT_TLS_CA, PERCEPT_TLS_CERT, PERCEPT_TLS_KEY and
        the first line of PERCEPT_TOKEN_FILE, as the percept CLI reads them.
        """
        self.channel = _open_channel(address, tls_ca or os.environ.get("PERCEPT_TLS_CA"),
                                     tls_cert or os.environ.get("PERCEPT_TLS_CERT"),
                                     tls_key or os.environ.get("PERCEPT_TLS_KEY"))
        token = token or _read_token(os.environ.get("PERCEPT_TOKEN_FILE"))
        self._metadata = (("authorization", f"Bearer {token}"),) if token else ()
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
        response = self._health(wrappers_pb2.StringValue(value=service), timeout=self.timeout,
                                metadata=self._metadata)
        return _SERVING_STATUS.get(response.value, "UNKNOWN")

    def list_models(self, all_versions=False):
        request = perception_pb2.ListModelsRequest(all_versions=all_versions)
        return list(self.stub.ListModels(request, timeout=self.timeout,
                                         metadata=self._metadata).models)

    def label(self, model, points, version=0, timeout=600.0, upload_id=None):
        """Labels an (N, 3) array of x y z (metres) with model NAME[:VERSION].

        With upload_id (from upload()), labels that uploaded cloud instead
        and points may be None.
        """
        name, _, pinned = model.partition(":")
        source = (cloud_pb2.CloudSource(upload_id=upload_id) if upload_id else
                  cloud_pb2.CloudSource(cloud=points_to_cloud(points)))
        request = perception_pb2.LabelRequest(
            model=perception_pb2.ModelRef(name=name, version=int(pinned or version)), cloud=source)
        response = self.stub.Label(request, timeout=timeout, metadata=self._metadata)
        return LabelResult(np.array(response.labels, dtype=np.int32),
                           np.array(response.confidence, dtype=np.float32),
                           list(response.class_names), response.model)

    def upload(self, points, chunk_bytes=2 << 20, timeout=600.0):
        """Streams an (N, 3) array to the server (UploadCloud); returns the Upload.

        For clouds over the server's unary limit (64 MiB by default): the
        header carries the layout, size and SHA-256, then the data follows
        in chunks. Name the result's upload_id in label(upload_id=...).
        """
        cloud = points_to_cloud(points)
        data = cloud.data
        cloud.ClearField("data")
        header = perception_pb2.CloudHeader(layout=cloud, size_bytes=len(data),
                                            sha256=hashlib.sha256(data).hexdigest())

        def chunks():
            yield perception_pb2.CloudChunk(header=header, data=data[:chunk_bytes])
            for start in range(chunk_bytes, len(data), chunk_bytes):
                yield perception_pb2.CloudChunk(data=data[start:start + chunk_bytes])

        return self.stub.UploadCloud(chunks(), timeout=timeout, metadata=self._metadata)

    def delete_upload(self, upload_id):
        self.stub.DeleteUpload(perception_pb2.DeleteUploadRequest(upload_id=upload_id),
                               timeout=self.timeout, metadata=self._metadata)


def service_config():
    """clients/service_config.json: retries for idempotent RPCs, round-robin."""
    with open(_SERVICE_CONFIG) as f:
        return f.read()


def channel_options():
    """The channel arguments of every percept client (as clients/cli/rpc.h)."""
    return [("grpc.max_receive_message_length", -1),
            ("grpc.max_send_message_length", -1),
            ("grpc.service_config", service_config()),
            ("grpc.enable_retries", 1),
            ("grpc.per_rpc_retry_buffer_size", 256 << 20),
            ("grpc.keepalive_time_ms", 20000),
            ("grpc.keepalive_timeout_ms", 10000),
            ("grpc.keepalive_permit_without_calls", 1)]


def _open_channel(address, tls_ca, tls_cert, tls_key):
    if not tls_ca:
        return grpc.insecure_channel(address, options=channel_options())

    def read(path):
        with open(path, "rb") as f:
            return f.read()

    credentials = grpc.ssl_channel_credentials(
        root_certificates=read(tls_ca),
        private_key=read(tls_key) if tls_cert else None,
        certificate_chain=read(tls_cert) if tls_cert else None)
    options = channel_options()
    if os.environ.get("PERCEPT_TLS_SERVER_NAME"):
        options.append(("grpc.ssl_target_name_override", os.environ["PERCEPT_TLS_SERVER_NAME"]))
    return grpc.secure_channel(address, credentials, options=options)


def _read_token(path):
    if not path:
        return None
    with open(path) as f:
        return f.readline().strip() or None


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
