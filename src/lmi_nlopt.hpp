// Private: small NLopt helpers shared by the analytic-center cross-check (lmi_nlopt.cpp) and
// the fast-sliding search (fast_sliding.cpp).
#pragma once

#include <nlopt.h>

#include <memory>
#include <type_traits>

namespace boostdesign::detail {

struct NloptDeleter {
  void operator()(nlopt_opt o) const { nlopt_destroy(o); }
};
// Owns an nlopt_opt (NLopt's C API: result codes instead of the C++ API's exceptions).
using NloptHandle = std::unique_ptr<std::remove_pointer_t<nlopt_opt>, NloptDeleter>;

// "NLOPT_XTOL_REACHED" etc.
const char* nlopt_result_text(nlopt_result r);

}  // namespace boostdesign::detail
