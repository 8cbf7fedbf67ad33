# 1S_en: 1/2 int u^T Gamma u dt (Eq. 36)
name: energy
