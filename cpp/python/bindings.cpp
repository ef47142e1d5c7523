// nanobind bindings of the header-only core (aerialswing._core).
#include <nanobind/nanobind.h>

namespace nb = nanobind;

NB_MODULE(_core, m) {
  m.doc() = "aerialswing C++ core (motion primitives, certified feasibility)";
}
