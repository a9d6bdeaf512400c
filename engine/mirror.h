// The left/right mirror of a clip: the same motion performed with the other side of the body
// (a wave with the left hand becomes one with the right hand, a left turn a right turn).
//
// How: the lateral axis of the rig is the axis along which its left/right joint pairs
// (canonical names left_X / right_X, joint_mapping.h) lie apart in the rest pose (X for every
// corpus rig). Mirroring reflects the motion across the plane normal to that axis: every
// joint's channels are exchanged with its partner's (joints without a partner keep theirs),
// a position on the lateral axis is negated, and rotations about the two other axes are
// negated (reflection M: M R M^-1 keeps a rotation about the lateral axis and reverses the
// others; Euler channels compose, so each channel is reflected on its own). The skeleton is
// kept as it is: it is taken to be symmetric (partners' offsets mirror images), as mocap rigs
// are. Mirroring twice gives the clip back bit for bit.
#pragma once

#include "engine/clip.h"
#include "engine/status.h"

namespace motiondb {

// The mirrored copy of `clip`. kInvalidArgument when the rig has no left/right joint pair with
// canonical names (nothing tells its sides apart), or when a pair's channel layouts differ
// (the message names the joints).
Result<Clip> MirrorClip(const Clip& clip);

// The lateral axis (0 = x, 1 = y, 2 = z) MirrorClip reflects across, or -1 without a
// left/right pair.
int LateralAxis(const Skeleton& skeleton);

}  // namespace motiondb
