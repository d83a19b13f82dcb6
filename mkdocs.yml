site_name: advice-gym
site_description: Reinforcement learning from unreliable advice
theme:
  name: material
nav:
  - Home: index.md
  - GuidedEnv tutorial: guided_env.md
  - Benchmarks: benchmarks.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
