site_name: advice-gym
site_description: Reinforcement learning from unreliable advice
theme:
  name: material
nav:
  - Home: index.md
  - GuidedEnv tutorial: guided_env.md
  - Loading advisors: advisors.md
  - The zoo: zoo.md
  - Source tasks: source_tasks.md
  - Training with LEA: training.md
  - Your own agent: your_agent.md
  - Sweeps and reports: experiments.md
  - Open details: open_details.md
  - Benchmarks: benchmarks.md
  - Results: results.md
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
