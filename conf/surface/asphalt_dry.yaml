# Table 2 of the paper (Burckhardt parameters)
name: asphalt_dry
c1: 1.2801
c2: 23.99
c3: 0.52
