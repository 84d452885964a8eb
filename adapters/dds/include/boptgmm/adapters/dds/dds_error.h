#pragma once
/// @file
/// The error the DDS adapter throws when Cyclone DDS refuses something.

#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// Cyclone DDS refused to make or use an entity (a participant, topic,
/// reader or writer) or a configuration. The message names the entity, the
/// topic or domain and Cyclone's return code text, e.g. "cannot create
/// writer on topic 'rt/cell1/ee_pose' (domain 3): Bad parameter".
class DdsError : public ExternalError {
 public:
  using ExternalError::ExternalError;
};

}  // namespace boptgmm
