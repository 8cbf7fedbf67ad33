# Table 2 of the paper (Burckhardt parameters)
name: ice
c1: 0.05
c2: 306.39
c3: 0.0
