# 1S_en: 1/2 int u^T Gamma u dt (Eq. 36)
name: energy
decay1: 0.01   # gamma1 of Table 3 case 1(a), when planner.decay[1] is null
