"""Plain result objects of the motiondb client (dataclasses, no protobuf inside).

Field names are those of proto/motiondb/v1/motiondb.proto. Units, as in the proto: angles in
degrees, times in seconds (frame_time is seconds per frame), frames 0-based, sizes in bytes,
energies in the paper's energy units (per second with the default per-second normalisation).
"""
from dataclasses import dataclass, field
from typing import Dict, List, Optional

ENERGY_MODES = ("rotvec", "euler", "paper")
NORMALIZATIONS = ("per-second", "none")
RULES = ("joints", "cardinality")
ORDERS = ("distance", "verdict_first")  # the first is the default


@dataclass
class AnalysisSettings:
    """How a signature is computed (docs/method.md section 2-3).

    energy_mode: "rotvec" (server default), "euler" or "paper"; None = server default.
    normalization: "per-second" (server default) or "none"; None = server default.
    clusters: number of joint clusters K; 0 = chosen automatically.
    """
    energy_mode: Optional[str] = None
    normalization: Optional[str] = None
    clusters: int = 0


@dataclass
class Provenance:
    """Where a server-made clip came from: operation ("blend"), parent ids (A, B) and the
    parameters used (cut_a, cut_b, before, after, align)."""
    operation: str = ""
    parent_ids: List[str] = field(default_factory=list)
    parameters: Dict[str, str] = field(default_factory=dict)


@dataclass
class EditLimit:
    """How far a joint's energy may move before it crosses into another cluster (energy
    units). upper and may_rise may be float('inf')."""
    lower: float = 0.0
    upper: float = 0.0
    may_rise: float = 0.0
    may_fall: float = 0.0


@dataclass
class JointSignature:
    """One joint's analysis. energy is E(j); energy_x/y/z its three weighted, normalised
    terms; cluster 0 is the major group; weight = H - depth."""
    name: str
    canonical: str
    depth: int
    weight: int
    energy: float
    energy_x: float
    energy_y: float
    energy_z: float
    cluster: int
    limit: EditLimit


@dataclass
class Cluster:
    """A joint cluster: member names (file order), mean energy EC and population stddev."""
    joints: List[str]
    energy: float
    stddev: float


@dataclass
class Signature:
    """A clip's signature. frame_time in seconds per frame; height is H, the depth of the
    joint tree counting End Sites (joint weights are H - depth), not the character's height:
    that is character_height (file length units, the Y extent of frame 0's pose). clusters by
    descending mean energy (clusters[0] is the major group)."""
    version: int
    settings: AnalysisSettings
    frames: int
    frame_time: float
    height: int
    rig: str
    joints: List[JointSignature]
    clusters: List[Cluster]
    major_joints: List[str]
    character_height: float = 0.0


@dataclass
class ClipInfo:
    """Metadata of a stored clip. frame_time and duration_seconds in seconds; size_bytes in
    bytes; created_unix_ms in milliseconds since 1970-01-01 UTC; joints counts ROOT and JOINT
    entries (not End Sites). signature is set only by Client.get(..., signature=True)."""
    id: str
    name: str
    tags: Dict[str, str]
    frames: int
    frame_time: float
    duration_seconds: float
    joints: int
    channels: int
    skeleton_id: str
    size_bytes: int
    created_unix_ms: int
    provenance: Optional[Provenance] = None
    signature: Optional[Signature] = None


@dataclass
class UploadResult:
    """The outcome of uploading one file. created is False when the same bytes were already
    stored (id is then the existing clip's). With Client.upload(..., on_error="skip"), a
    failed file has clip None and error set to the MotionDbError."""
    path: str
    id: str = ""
    created: bool = False
    clip: Optional[ClipInfo] = None
    error: Optional[Exception] = None


@dataclass
class UploadProgress:
    """Passed to the upload progress callback once per file, when it is done (stored, or
    refused with on_error="skip": then error is set). Sizes in bytes; file_index is 0-based."""
    path: str
    file_index: int
    file_count: int
    bytes_sent: int
    bytes_total: int
    done: bool = True
    error: Optional[Exception] = None


@dataclass
class SimilarResult:
    """One FindSimilar result: the paper's verdict (similar), |EC difference| of the major
    groups (energy units), the ranking distance (>= 0, dimensionless), how joints were matched
    ("name" or "canonical:<rigA>-><rigB>"), the joints left out of the match, and whether it
    was found through the query's left/right mirror (similar(..., mirrored=True))."""
    clip: ClipInfo
    similar: bool
    delta_energy: float
    distance: float
    mapping: str
    unmatched_joints: List[str]
    mirrored: bool = False


@dataclass
class SimilarResponse:
    """The query clip id ("" for a file or bytes query) and the ordered results. Iterating
    over it iterates over the results."""
    query: str
    results: List[SimilarResult]

    def __iter__(self):
        return iter(self.results)

    def __len__(self):
        return len(self.results)

    def __getitem__(self, i):
        return self.results[i]


@dataclass
class BlendQuality:
    """Peak joint angular accelerations, degrees per second squared: inside the output's blend
    window, in the same window of a plain cut, and over the whole of A and of B."""
    blend_peak: float
    cut_peak: float
    source_a_peak: float
    source_b_peak: float


class BlendResult(bytes):
    """The blended clip's BVH bytes (a bytes object), with the blend's figures as attributes:
    quality (BlendQuality), t1, t0, t2 (the window in output frames; t0 = cut_a), frames,
    frame_time (seconds per frame), stored_clip_id ("" unless store=True) and created (with
    store: False when an identical clip was already stored). bvh_omitted is True when the server
    left the bytes out (omit_bvh, or larger than its cap): fetch them with download().
    cut_a, cut_b: the cut used (chosen by the server with auto_cut). auto_cut: an AutoCut
    (cost in file length units, pairs_compared) or None. max_offset_difference (file length
    units) and max_offset_joint: how far B's bone offsets are from A's (A's are output).
    clip_a, clip_b: (id, name) of the clips the handles named."""

    def __new__(cls, data, **fields):
        obj = super().__new__(cls, data)
        for k, v in fields.items():
            setattr(obj, k, v)
        return obj

    def __repr__(self):
        return "BlendResult(%d bytes, frames=%d, t1=%d, t0=%d, t2=%d, stored_clip_id=%r)" % (
            len(self), self.frames, self.t1, self.t0, self.t2, self.stored_clip_id)


@dataclass
class AutoCut:
    """What Client.blend(auto_cut=True) chose: the cut frames and their cost (the pose and
    velocity difference in the body's own frame, file length units; engine/auto_cut.h)."""
    cut_a: int
    cut_b: int
    cost: float
    pairs_compared: int


@dataclass
class MinorJoint:
    """A minor joint (cluster >= 1) with its energy and how far it may change (EditLimit)."""
    name: str
    cluster: int
    energy: float
    limit: EditLimit


@dataclass
class Recommendation:
    """RecommendEdits: edit major_joints to get a different motion, minor_joints within their
    limits to keep it similar; recommendation says the same in words."""
    clip: ClipInfo
    major_joints: List[str]
    minor_joints: List[MinorJoint]
    recommendation: str


@dataclass
class Analysis:
    """Analyze: a clip's signature, computed without storing it, plus its joint and channel
    counts."""
    signature: Signature
    joints: int
    channels: int


@dataclass
class Stats:
    """GetStats: stored clips, their total frames, distinct skeletons, database size in bytes,
    server uptime in seconds and server version."""
    clips: int
    frames: int
    skeletons: int
    database_bytes: int
    uptime_seconds: float
    version: str
