# Table 2 of the paper (Burckhardt parameters)
name: cobblestones_wet
c1: 0.4004
c2: 33.7080
c3: 0.1204
