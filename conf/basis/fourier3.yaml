# u = Ps(t) lambda with harmonics up to order p = 3. lambda0 per wheel: lambda0_head, then
# lambda0_tail for the rest (the paper's (0.5, 0.01, 0.01, 0.001, ...), the schema's default),
# or a whole vector in lambda0.
order: 3
