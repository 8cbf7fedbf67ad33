# The planner's settings (Eqs. 46/47, stopping, integrator, budgets). Their defaults live in one
# place, the core's dataclasses (slipplan/planning/problem.py PlannerOptions,
# slipplan/simulation/options.py IntegratorOptions), and their allowed ranges in slipplan/validation.py; this file repeats
# neither. See every value with `slipplan --cfg job --package planner`; override any of them:
#   slipplan planner.decay=[0.5,0.1] planner.stop_rule=secondary planner.max_run_s=300
#   decay        [gamma0, gamma1]; null gamma1: the objective's own (objective.decay1, its task's decay)
#   tol          stop when |y(T) - y_d| < tol;   max_iter, stop_rule (first | secondary)
#   secondary_rtol, secondary_max_iter           the secondary phase of stop_rule=secondary
#   rtol, atol, max_steps, max_simulation_s      each simulation's tolerances and budgets
#   integrator   BDF (compiled loop, the default) | LSODA | Radau   (README "Integrators")
#   fallback     BDF | LSODA | Radau | none       tried when a simulation fails
#   max_run_s    the whole run's wall-clock budget
#   method       ecsa (Eqs. 46/47, the paper's fixed decay; the default) | robust (Levenberg-Marquardt:
#                a step is accepted only if |0e| does not grow; see README "The planner")
#   damping0, damping_factor, damping_max        robust's initial relative damping, its growth factor
#                after a rejected step, and the damping past which the run ends `infeasible`
