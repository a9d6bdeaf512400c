"""Exceptions raised by the motiondb client.

Every failed call raises a MotionDbError (or a subclass named after its gRPC status code), never
a raw grpc.RpcError, so a pipeline can write ``except motiondb.NotFound:``.
"""
import re

_BVH_LOCATION = re.compile(r"^(\d+):(\d+): ")


class MotionDbError(Exception):
    """A call to motiondbd failed.

    Attributes:
      code: the gRPC status code name, e.g. "NOT_FOUND", "INVALID_ARGUMENT".
      message: the server's readable message (for bad BVH it starts "LINE:COL: ").
      details: a dict of extra information: "method" (the RPC), "path" (the local file, when the
        call was about one), and any text trailing metadata the server sent.
    """

    def __init__(self, code, message, details=None):
        self.code = code
        self.message = message
        self.details = dict(details or {})
        where = self.details.get("path")
        super().__init__("%s: %s%s" % (code, (where + ": ") if where else "", message))


class InvalidArgument(MotionDbError):
    """Malformed BVH or a bad parameter. For BVH errors, line and column are the 1-based
    position of the offending token (None when the message carries no location)."""

    def __init__(self, code, message, details=None):
        super().__init__(code, message, details)
        m = _BVH_LOCATION.match(message or "")
        self.line = int(m.group(1)) if m else None
        self.column = int(m.group(2)) if m else None


class NotFound(MotionDbError):
    """An unknown clip id."""


class AlreadyExists(MotionDbError):
    """A unique thing that is already there."""


class FailedPrecondition(MotionDbError):
    """Valid input that cannot be used here, e.g. blending clips with different skeletons."""


class ResourceExhausted(MotionDbError):
    """A server cap (clip bytes, frames, message size) was exceeded."""


class PermissionDenied(MotionDbError):
    """The token's role is too low for this call (the message names the role needed)."""


class Unauthenticated(MotionDbError):
    """No token, or a token the server does not know."""


class Unavailable(MotionDbError):
    """The server cannot be reached, or is transiently busy; retrying may succeed."""


class DeadlineExceeded(MotionDbError):
    """The call's timeout passed before the server answered."""


class Cancelled(MotionDbError):
    """The call was cancelled."""


class Internal(MotionDbError):
    """A bug or unexpected error on the server."""


_BY_CODE = {
    "INVALID_ARGUMENT": InvalidArgument,
    "NOT_FOUND": NotFound,
    "ALREADY_EXISTS": AlreadyExists,
    "FAILED_PRECONDITION": FailedPrecondition,
    "RESOURCE_EXHAUSTED": ResourceExhausted,
    "PERMISSION_DENIED": PermissionDenied,
    "UNAUTHENTICATED": Unauthenticated,
    "UNAVAILABLE": Unavailable,
    "DEADLINE_EXCEEDED": DeadlineExceeded,
    "CANCELLED": Cancelled,
    "INTERNAL": Internal,
}


def error_for(code, message, details=None):
    """The exception class for a gRPC code name, instantiated."""
    return _BY_CODE.get(code, MotionDbError)(code, message, details)


def from_rpc_error(err, method, path=None):
    """Converts a grpc.RpcError (a grpc.Call) into the matching MotionDbError."""
    code = err.code().name if hasattr(err, "code") and err.code() is not None else "UNKNOWN"
    message = err.details() if hasattr(err, "details") else str(err)
    details = {"method": method}
    if path is not None:
        details["path"] = str(path)
    try:
        for key, value in err.trailing_metadata() or ():
            if not key.endswith("-bin") and isinstance(value, str):
                details[key] = value
    except Exception:  # not every RpcError is a Call (e.g. a channel failure)
        pass
    return error_for(code, message or "", details)
