// settle/models: the built-in controllers, one line each, in the order of controller.kind's
// choices. Each NAME is declared by `ControllerInfo NAME_controller()` in a file of this
// directory (CMake builds every .cpp here).
SETTLE_CONTROLLER(none)
SETTLE_CONTROLLER(cffop_fnitsmc)
SETTLE_CONTROLLER(cffop_fnitsmc_nn)
SETTLE_CONTROLLER(cffop_fnitsmc_nn_aso)
SETTLE_CONTROLLER(afnitsmc)
SETTLE_CONTROLLER(anftsmc)
