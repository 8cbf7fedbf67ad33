# Eq. 46/47: decay = [gamma0, gamma1]; stop when |y(T) - y_d| < tol
decay: [0.5, null]      # [gamma0, gamma1]; null gamma1: the objective's own (objective/*.yaml)
tol: 1.0e-4
max_iter: 200
stop_rule: first         # first | secondary
secondary_rtol: 1.0e-3   # stop_rule=secondary: stop when 1K falls by less than this per iteration
secondary_max_iter: 500
rtol: 1.0e-8             # integrator tolerances (state, variational equation, integrals)
atol: 1.0e-10
