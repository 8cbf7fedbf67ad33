# 1S_slip: int |A(x1) x2|^2 dt (Eq. 37)
name: slip
