# no secondary task (0S only)
name: none
