# Table 2 of the paper (Burckhardt parameters)
name: concrete_dry
c1: 1.1973
c2: 25.168
c3: 0.5373
