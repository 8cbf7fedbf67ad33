# 1S_slip: int |A(x1) x2|^2 dt (Eq. 37)
name: slip
decay1: 2.5    # gamma1 of Table 3 cases 2(a), 2(b), when planner.decay[1] is null
