# Table 2 of the paper (Burckhardt parameters)
name: asphalt_wet
c1: 0.857
c2: 33.822
c3: 0.347
