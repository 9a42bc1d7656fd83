// settle/models: the FNITSM family's typed parameters (models/controllers/cffop.cpp), for the
// code that builds one directly (tests, benchmarks) and for verify's checks of the paper's
// conditions. Everything else goes through the registry (models/registry.hpp).
#pragma once

#include <memory>
#include <string_view>

#include "models/closed_loop.hpp"
#include "models/params.hpp"

namespace settle::models {

class ParamValues;

// A controller of the family from its typed parameters (p.variant chooses which).
std::unique_ptr<Controller> make_controller(const CffopParams& p, int joints, const LoopOptions& opts);
// The family's parameters from the values the loader read (CffopParams' defaults for keys
// the values do not hold); `variant` stays Cffop: set it from the controller's name.
CffopParams fnitsm_params(const ParamValues& p);
// The variant named `name` ("cffop_fnitsmc", ..., "afnitsmc"); false for other controllers.
bool fnitsm_variant(std::string_view name, FnitsmVariant* v);

// The ANFTSMC baseline from its typed parameters (models/controllers/anftsmc.cpp).
std::unique_ptr<Controller> make_anftsmc(const AnftsmcParams& p, int joints);

}  // namespace settle::models
