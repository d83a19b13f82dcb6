# The README's main job in the authors' regime, until it became today's regime's comparison
# (experiments/main.yaml). From Fig. 5 at the scale of a 2-core machine
# (experiments/cpu/fig5-advisor-quality.yaml, the same runs): LEA-V, residual learning and DDPG
# with one weak advisor (DDPG on Hopper-v5 after 5,000 steps), 3 seeds each. Residual learning
# stays at the advisor's level while DDPG doubles it; with 3 seeds a condition the report's
# brackets are not 95% intervals, and the claims tool gives no verdict on them.
name: main (LEA-V, RPL and DDPG with a weak advisor, Hopper-v5)
base:
  env_id: Hopper-v5
  preset: authors
  total_steps: 150000
  eval_episodes: 5
methods: [lea-v, rpl, none]
libraries:
  weak: [{format: zoo, path: ddpg-Hopper-weak}]
seeds: [0, 1, 2]
last_evaluations: 3
threshold: 300
