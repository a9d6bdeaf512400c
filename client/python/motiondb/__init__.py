"""motiondb: the Python client of the motiondb motion-capture database service.

    import motiondb
    db = motiondb.Client("127.0.0.1:50051", token=None)
    result = db.upload("walk.bvh", tags={"project": "demo"})
    hits = db.similar(result.id, limit=5)
    bvh = db.blend(a_id, b_id, cut_a=100, cut_b=20)   # bytes

The gRPC stubs (motiondb.v1.motiondb_pb2, motiondb_pb2_grpc) are generated from
proto/motiondb/v1/motiondb.proto at build time; see the README section "Python client".
"""
from .errors import (AlreadyExists, Cancelled, DeadlineExceeded, FailedPrecondition, Internal,
                     InvalidArgument, MotionDbError, NotFound, PermissionDenied,
                     ResourceExhausted, Unauthenticated, Unavailable)
from .types import (Analysis, AnalysisSettings, AutoCut, BlendQuality, BlendResult, ClipInfo, Cluster,
                    EditLimit, JointSignature, MinorJoint, Provenance, Recommendation, Signature,
                    SimilarResponse, SimilarResult, Stats, UploadProgress, UploadResult)
from .client import Client

__version__ = "0.1.0"

__all__ = [
    "Client", "MotionDbError", "InvalidArgument", "NotFound", "AlreadyExists",
    "FailedPrecondition", "ResourceExhausted", "PermissionDenied", "Unauthenticated",
    "Unavailable", "DeadlineExceeded", "Cancelled", "Internal", "Analysis", "AnalysisSettings", "AutoCut",
    "BlendQuality", "BlendResult", "ClipInfo", "Cluster", "EditLimit", "JointSignature",
    "MinorJoint", "Provenance", "Recommendation", "Signature", "SimilarResponse",
    "SimilarResult", "Stats", "UploadProgress", "UploadResult",
]
