// Compiled as a consumer of throwbench_model only, i.e. with the model layer's view of the tree.
// layering_probe_same_layer: a model header builds. layering_probe_upward: an OCP header (a higher
// layer) is not found, so the build fails on that line and no other.
#include "problem/model/robot.hpp"
#ifdef THROWBENCH_LAYERING_UPWARD
#include "problem/ocp/scenario.hpp"
#endif

int throwbench_layering_probe() { return static_cast<int>(sizeof(tb::RobotParams)); }
