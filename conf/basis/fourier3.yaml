# u = Ps(t) lambda with harmonics up to order p; lambda0 per wheel = head, then tail for the rest
order: 3
lambda0_head: [0.5, 0.01, 0.01]
lambda0_tail: 0.001
lambda0: null
