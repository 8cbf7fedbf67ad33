# Table 2 of the paper (Burckhardt parameters)
name: snow
c1: 0.1946
c2: 94.129
c3: 0.0646
