# no secondary task (0S only)
name: none
decay1: 0.0
