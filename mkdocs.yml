site_name: advice-gym
site_description: Reinforcement learning from unreliable advice
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Tutorials:
      - Wrap an environment: guided_env.md
      - Advisors from SB3, TorchRL, ONNX: advisors.md
      - Source tasks and your own advisor: source_tasks.md
      - Your own agent: your_agent.md
      - The trainer, in Python and YAML: training.md
      - Sweeps and reports: experiments.md
  - The zoo: zoo.md
  - Results: results.md
  - Open details: open_details.md
  - Benchmarks: benchmarks.md
  - API reference:
      - advice_gym: api/core.md
      - advice_gym.algorithms: api/algorithms.md
      - adapters.formats: api/formats.md
      - adapters.source_tasks: api/source_tasks.md
      - adapters.agents: api/agents.md
      - adapters.sweeps, adapters.cli: api/sweeps.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            merge_init_into_class: true
markdown_extensions:
  - admonition
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - tables
  - toc:
      permalink: true
