site_name: hybrid_nav
site_description: >-
  Hybrid behaviour orchestration for robotics: py_trees phases handing leaves to learned and
  classical controllers in PyBullet
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/generate.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - Commands: commands.md
      - Scenario files: scenarios.md
      - Scenario reference: reference/scenario.md
      - Tree grammar: tree-grammar.md
      - Behaviour library: behaviours.md
      - Success conditions: success.md
      - Plugins and the registry: plugins.md
      - Python API: python-api.md
      - Recording a run: recording.md
      - BT.CPP XML, Groot2 and replay: btcpp-replay.md
      - Honest sensing: sensing.md
      - Landmark perception: perception.md
      - Tasks: tasks.md
      - Learned controllers: controllers.md
      - The classical grasp: grasp.md
      - Search and recovery: navigation.md
      - Falsification: falsify.md
      - Sweeps and clusters: cluster.md
      - Tuning a learner: tune.md
  - Tutorials:
      - Your own behaviour: tutorials/behaviour.md
      - Your own controller: tutorials/controller.md
      - Your own learner: tutorials/learner.md
      - Your own task: tutorials/task.md
      - Your own success condition: tutorials/success.md
  - Learners:
      - learners/index.md
      - Learner configs: reference/learners.md
      - actor_critic: learners/actor_critic.md
      - sarsa: learners/sarsa.md
      - mac: learners/mac.md
      - gaussian_ac: learners/gaussian_ac.md
      - homing: learners/homing.md
      - sac_her: learners/sac_her.md
      - cacla: learners/cacla.md
  - Benchmarks: benchmarks.md
  - Learning spec: learning-spec.md
