// The one instantiation of the model's entry points for double, AD1 and AD2 (model.hpp declares them extern).
#include "problem/model/model.hpp"

namespace tb {

TB_MODEL_INSTANCES(, double)
TB_MODEL_INSTANCES(, AD1)
TB_MODEL_INSTANCES(, AD2)

}  // namespace tb
