# Table 2 of the paper (Burckhardt parameters)
name: cobblestones_dry
c1: 1.3713
c2: 6.4565
c3: 0.6691
