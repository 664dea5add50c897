// How a model evaluation went (model/control_model.hpp, model/kinematics.hpp): every model
// function returns a ModelStatus instead of NaN, and documents what its outputs are then.
#pragma once

namespace helicontrol {

enum class ModelStatus : unsigned char {
  kOk = 0,
  kNonFinite,             ///< an input was NaN or infinite; outputs zeroed
  kAttitudeOutOfDomain,   ///< |phi| > a_phi or |theta| > a_theta (W near singular); outputs zeroed
  kSingularInput,         ///< T_m <= 0 or |phi_d| >= pi/2: dF_T/du_t is singular (outputs valid)
  kOutsideInputDomain,    ///< a wanted acceleration that no admissible u_t produces (inverse only)
};

inline const char* to_string(ModelStatus s) {
  switch (s) {
    case ModelStatus::kOk: return "ok";
    case ModelStatus::kNonFinite: return "non-finite input";
    case ModelStatus::kAttitudeOutOfDomain: return "attitude outside the model domain";
    case ModelStatus::kSingularInput: return "singular translational input (T_m <= 0 or |phi_d| >= pi/2)";
    case ModelStatus::kOutsideInputDomain: return "wanted acceleration outside the input domain";
  }
  return "unknown";
}

}  // namespace helicontrol
