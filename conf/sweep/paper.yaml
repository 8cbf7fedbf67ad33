# @package _global_
# The twelve runs of the paper: `slipplan -m +sweep=paper`
hydra:
  sweeper:
    params:
      experiment: fig3,fig4,fig5,fig6,table3_1a,table3_1a_energy,table3_1b,table3_1b_energy,table3_2a,table3_2a_slip,table3_2b,table3_2b_slip
