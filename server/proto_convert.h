// Conversions between the engine/storage types and the motiondb.v1 messages. Pure functions,
// no I/O; request decoding validates and answers kInvalidArgument naming the field.
#pragma once

#include "engine/blend.h"
#include "engine/signature.h"
#include "engine/similarity.h"
#include "motiondb/v1/motiondb.pb.h"
#include "storage/repository.h"

namespace motiondb::server {

namespace v1 = ::motiondb::v1;

// UNSPECIFIED fields take the engine defaults; unknown enum numbers are kInvalidArgument.
// clusters must be in 0..64.
Result<AnalysisOptions> FromProto(const v1::AnalysisSettings& settings);
Result<SimilarityRule> FromProto(v1::SimilarityRule rule);

v1::AnalysisSettings ToProtoSettings(const Signature& signature);
void ToProto(const ClipInfo& info, v1::ClipInfo* out);
void ToProto(const Signature& signature, v1::Signature* out);
void ToProto(const EditLimit& limit, v1::EditLimit* out);
void ToProto(const BlendQuality& quality, v1::BlendQuality* out);

// The readable advice of RecommendEdits (docs/method.md section 3): edit minor joints within their
// limits for a similar motion, major joints for a different one.
std::string RecommendationText(const Signature& signature);

}  // namespace motiondb::server
